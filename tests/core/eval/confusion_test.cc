#include "core/eval/confusion.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace percept::eval {
namespace {

using ::testing::HasSubstr;

// truth \ predicted   a  b  c
//   a                 3  1  0   (+1 predicted -1)
//   b                 0  2  2
//   c                 0  0  0
// plus one pair with truth -1 (ignored).
ConfusionMatrix Example() {
  ConfusionMatrix m({"a", "b", "c"});
  m.Add({0, 0, 0, 0, 0, 1, 1, 1, 1, -1}, {0, 0, 0, 1, -1, 1, 1, 2, 2, 0});
  return m;
}

TEST(ConfusionMatrixTest, CountsAndScoresOfAHandComputedExample) {
  const ConfusionMatrix m = Example();
  EXPECT_EQ(m.total(), 9);
  EXPECT_EQ(m.count(0, 0), 3);
  EXPECT_EQ(m.count(0, 1), 1);
  EXPECT_EQ(m.count(1, 2), 2);
  EXPECT_EQ(m.count(2, 2), 0);
  EXPECT_DOUBLE_EQ(m.OverallAccuracy(), 5.0 / 9.0);

  const ClassScores a = m.Scores(0);
  EXPECT_DOUBLE_EQ(a.precision, 1.0);
  EXPECT_DOUBLE_EQ(a.recall, 3.0 / 5.0);
  EXPECT_DOUBLE_EQ(a.f1, 0.75);
  EXPECT_EQ(a.support, 5);
  const ClassScores b = m.Scores(1);
  EXPECT_DOUBLE_EQ(b.precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(b.recall, 0.5);
  EXPECT_DOUBLE_EQ(b.f1, 4.0 / 7.0);
  EXPECT_EQ(b.support, 4);
  const ClassScores c = m.Scores(2);  // predicted twice, never true
  EXPECT_DOUBLE_EQ(c.precision, 0);
  EXPECT_DOUBLE_EQ(c.recall, 0);
  EXPECT_EQ(c.support, 0);
  // Classes without support are left out of the macro mean.
  EXPECT_DOUBLE_EQ(m.MacroF1(), (0.75 + 4.0 / 7.0) / 2);
}

TEST(ConfusionMatrixTest, MergeAddsCounts) {
  ConfusionMatrix m = Example();
  m.Merge(Example());
  EXPECT_EQ(m.total(), 18);
  EXPECT_EQ(m.count(0, 0), 6);
  EXPECT_DOUBLE_EQ(m.OverallAccuracy(), 5.0 / 9.0);
}

TEST(ConfusionMatrixTest, OutOfRangeLabelsAreHandled) {
  ConfusionMatrix m({"a", "b"});
  m.Add(5, 0);  // unknown truth: ignored
  m.Add(0, 7);  // unknown prediction: wrong
  EXPECT_EQ(m.total(), 1);
  EXPECT_EQ(m.Scores(0).support, 1);
  EXPECT_DOUBLE_EQ(m.OverallAccuracy(), 0);
  EXPECT_EQ(m.count(9, 9), 0);
  EXPECT_EQ(m.Scores(9).support, 0);
}

TEST(ConfusionMatrixTest, EmptyMatrixScoresZero) {
  const ConfusionMatrix m({"a"});
  EXPECT_DOUBLE_EQ(m.OverallAccuracy(), 0);
  EXPECT_DOUBLE_EQ(m.MacroF1(), 0);
}

TEST(ConfusionMatrixTest, JsonHasExactlyTheEvalKeys) {
  const nlohmann::json j = Example().ToJson();
  std::vector<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.push_back(key);
  EXPECT_THAT(keys, ::testing::UnorderedElementsAre("overall_accuracy", "macro_f1", "per_class",
                                                    "confusion", "class_names"));
  EXPECT_DOUBLE_EQ(j["overall_accuracy"].get<double>(), 5.0 / 9.0);
  EXPECT_DOUBLE_EQ(j["per_class"]["b"]["recall"].get<double>(), 0.5);
  EXPECT_EQ(j["per_class"]["a"]["support"].get<int64_t>(), 5);
  EXPECT_EQ(j["per_class"]["a"].size(), 4u);
  EXPECT_EQ(j["confusion"], nlohmann::json::parse("[[3,1,0],[0,2,2],[0,0,0]]"));
  EXPECT_EQ(j["class_names"], nlohmann::json::parse(R"(["a","b","c"])"));
}

TEST(ConfusionMatrixTest, TableIsAligned) {
  ConfusionMatrix m({"wire", "vegetation"});
  m.Add({0, 1, 1}, {0, 1, 0});
  const std::string table = m.ToTable();
  EXPECT_THAT(table, HasSubstr("precision"));
  EXPECT_THAT(table, HasSubstr("overall accuracy 0.667"));
  // Every row of each block has the same width.
  std::vector<size_t> widths;
  size_t start = 0;
  while (start < table.size()) {
    const size_t end = table.find('\n', start);
    widths.push_back(end - start);
    start = end + 1;
  }
  ASSERT_EQ(widths.size(), 8u);  // header, 2 classes, summary, blank, header, 2 rows
  EXPECT_EQ(widths[0], widths[1]);
  EXPECT_EQ(widths[1], widths[2]);
  EXPECT_EQ(widths[5], widths[6]);
  EXPECT_EQ(widths[6], widths[7]);
}

}  // namespace
}  // namespace percept::eval
