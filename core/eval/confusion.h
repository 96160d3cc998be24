// Scoring of per-point labelings: confusion matrix, overall accuracy,
// per-class precision / recall / F1 and macro F1, as a text table and as the
// JSON every `percept eval` prints (keys overall_accuracy, macro_f1,
// per_class {name: {precision, recall, f1, support}}, confusion (rows =
// truth), class_names).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace percept::eval {

struct ClassScores {
  double precision = 0, recall = 0, f1 = 0;
  int64_t support = 0;  // Points whose truth is the class.
};

class ConfusionMatrix {
 public:
  explicit ConfusionMatrix(std::vector<std::string> class_names);

  // Ignores pairs whose truth is < 0; a prediction < 0 counts as wrong (it
  // lands in no column but still counts toward the support).
  void Add(int32_t truth, int32_t predicted);
  void Add(const std::vector<int32_t>& truth, const std::vector<int32_t>& predicted);
  void Merge(const ConfusionMatrix& other);

  int num_classes() const { return static_cast<int>(names_.size()); }
  const std::vector<std::string>& class_names() const { return names_; }
  int64_t count(int truth, int predicted) const;
  int64_t total() const { return total_; }

  double OverallAccuracy() const;
  ClassScores Scores(int k) const;
  double MacroF1() const;  // Mean F1 over classes with support > 0.

  nlohmann::json ToJson() const;
  std::string ToTable() const;

 private:
  std::vector<std::string> names_;
  std::vector<int64_t> counts_;  // truth-major
  std::vector<int64_t> support_;
  int64_t total_ = 0;
};

}  // namespace percept::eval
