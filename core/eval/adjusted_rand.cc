#include "core/eval/adjusted_rand.h"

#include <map>
#include <utility>

#include "absl/strings/str_cat.h"

namespace percept::eval {

absl::StatusOr<double> AdjustedRandIndex(const std::vector<int>& a, const std::vector<int>& b) {
  if (a.size() != b.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("adjusted Rand index: ", a.size(), " vs ", b.size(), " items"));
  }
  if (a.size() < 2) return absl::InvalidArgumentError("adjusted Rand index: fewer than 2 items");
  std::map<std::pair<int, int>, double> joint;
  std::map<int, double> rows, cols;
  for (size_t i = 0; i < a.size(); ++i) ++joint[{a[i], b[i]}], ++rows[a[i]], ++cols[b[i]];
  const auto pairs = [](double n) { return n * (n - 1) / 2; };
  double index = 0, sum_a = 0, sum_b = 0;
  for (const auto& [key, n] : joint) index += pairs(n);
  for (const auto& [key, n] : rows) sum_a += pairs(n);
  for (const auto& [key, n] : cols) sum_b += pairs(n);
  const double expected = sum_a * sum_b / pairs(static_cast<double>(a.size()));
  const double maximum = (sum_a + sum_b) / 2;
  return maximum == expected ? 1.0 : (index - expected) / (maximum - expected);
}

}  // namespace percept::eval
