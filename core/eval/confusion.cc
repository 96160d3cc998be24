#include "core/eval/confusion.h"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <utility>

namespace percept::eval {

ConfusionMatrix::ConfusionMatrix(std::vector<std::string> class_names)
    : names_(std::move(class_names)),
      counts_(names_.size() * names_.size(), 0),
      support_(names_.size(), 0) {}

void ConfusionMatrix::Add(int32_t truth, int32_t predicted) {
  const int k = num_classes();
  if (truth < 0 || truth >= k) return;
  ++support_[truth];
  ++total_;
  if (predicted >= 0 && predicted < k) ++counts_[static_cast<size_t>(truth) * k + predicted];
}

void ConfusionMatrix::Add(const std::vector<int32_t>& truth,
                          const std::vector<int32_t>& predicted) {
  const size_t n = std::min(truth.size(), predicted.size());
  for (size_t i = 0; i < n; ++i) Add(truth[i], predicted[i]);
}

void ConfusionMatrix::Merge(const ConfusionMatrix& other) {
  if (other.names_ != names_) return;
  for (size_t i = 0; i < counts_.size(); ++i) counts_[i] += other.counts_[i];
  for (size_t i = 0; i < support_.size(); ++i) support_[i] += other.support_[i];
  total_ += other.total_;
}

int64_t ConfusionMatrix::count(int truth, int predicted) const {
  const int k = num_classes();
  if (truth < 0 || truth >= k || predicted < 0 || predicted >= k) return 0;
  return counts_[static_cast<size_t>(truth) * k + predicted];
}

double ConfusionMatrix::OverallAccuracy() const {
  if (total_ == 0) return 0;
  int64_t correct = 0;
  for (int k = 0; k < num_classes(); ++k) correct += count(k, k);
  return static_cast<double>(correct) / static_cast<double>(total_);
}

ClassScores ConfusionMatrix::Scores(int k) const {
  ClassScores s;
  if (k < 0 || k >= num_classes()) return s;
  int64_t predicted = 0;
  for (int t = 0; t < num_classes(); ++t) predicted += count(t, k);
  const double tp = static_cast<double>(count(k, k));
  s.support = support_[k];
  s.precision = predicted > 0 ? tp / static_cast<double>(predicted) : 0;
  s.recall = s.support > 0 ? tp / static_cast<double>(s.support) : 0;
  s.f1 = s.precision + s.recall > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0;
  return s;
}

double ConfusionMatrix::MacroF1() const {
  double sum = 0;
  int n = 0;
  for (int k = 0; k < num_classes(); ++k) {
    if (support_[k] == 0) continue;
    sum += Scores(k).f1;
    ++n;
  }
  return n > 0 ? sum / n : 0;
}

nlohmann::json ConfusionMatrix::ToJson() const {
  nlohmann::json per_class = nlohmann::json::object();
  nlohmann::json confusion = nlohmann::json::array();
  for (int k = 0; k < num_classes(); ++k) {
    const ClassScores s = Scores(k);
    per_class[names_[k]] = {
        {"precision", s.precision}, {"recall", s.recall}, {"f1", s.f1}, {"support", s.support}};
    nlohmann::json row = nlohmann::json::array();
    for (int p = 0; p < num_classes(); ++p) row.push_back(count(k, p));
    confusion.push_back(std::move(row));
  }
  return {{"overall_accuracy", OverallAccuracy()},
          {"macro_f1", MacroF1()},
          {"per_class", std::move(per_class)},
          {"confusion", std::move(confusion)},
          {"class_names", names_}};
}

namespace {

std::string Pad(const std::string& text, size_t width, bool left) {
  if (text.size() >= width) return text;
  const std::string fill(width - text.size(), ' ');
  return left ? text + fill : fill + text;
}

std::string Fixed(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3f", value);
  return buffer;
}

}  // namespace

std::string ConfusionMatrix::ToTable() const {
  const std::string corner = "truth\\pred";
  size_t name_width = corner.size();
  for (const auto& name : names_) name_width = std::max(name_width, name.size());
  size_t cell = 9;
  for (int64_t s : support_) cell = std::max(cell, std::to_string(s).size() + 1);
  for (const auto& name : names_) cell = std::max(cell, name.size() + 1);

  std::ostringstream out;
  out << Pad("class", name_width, true) << Pad("precision", cell + 1, false)
      << Pad("recall", cell + 1, false) << Pad("f1", cell + 1, false)
      << Pad("support", cell + 1, false) << "\n";
  for (int k = 0; k < num_classes(); ++k) {
    const ClassScores s = Scores(k);
    out << Pad(names_[k], name_width, true) << Pad(Fixed(s.precision), cell + 1, false)
        << Pad(Fixed(s.recall), cell + 1, false) << Pad(Fixed(s.f1), cell + 1, false)
        << Pad(std::to_string(s.support), cell + 1, false) << "\n";
  }
  out << "overall accuracy " << Fixed(OverallAccuracy()) << ", macro F1 " << Fixed(MacroF1())
      << ", " << total_ << " points\n\n";

  out << Pad(corner, name_width, true);
  for (const auto& name : names_) out << Pad(name, cell + 1, false);
  out << "\n";
  for (int t = 0; t < num_classes(); ++t) {
    out << Pad(names_[t], name_width, true);
    for (int p = 0; p < num_classes(); ++p)
      out << Pad(std::to_string(count(t, p)), cell + 1, false);
    out << "\n";
  }
  return out.str();
}

}  // namespace percept::eval
