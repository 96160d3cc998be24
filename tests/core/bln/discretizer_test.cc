// EM discretization: the cross-validated cluster count and the bins.
#include "core/bln/discretizer.h"

#include <random>

#include <gtest/gtest.h>

namespace percept::bln {
namespace {

std::vector<double> Mixture(const std::vector<double>& centres, int per_cluster, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<double> values;
  for (double c : centres) {
    for (int i = 0; i < per_cluster; ++i) values.push_back(c + noise(rng));
  }
  return values;
}

TEST(Discretizer, PicksTheTrueClusterCountOnWellSeparatedData) {
  for (const auto& centres : std::vector<std::vector<double>>{{0, 5}, {0, 5, 10}, {-3, 0, 4, 9}}) {
    auto d = Discretizer::Fit(Mixture(centres, 80, 7), {});
    ASSERT_TRUE(d.ok()) << d.status();
    EXPECT_EQ(d->bins(), static_cast<int>(centres.size()));
    for (size_t k = 0; k < centres.size(); ++k) {
      EXPECT_NEAR(d->means()[k], centres[k], 0.1);
      EXPECT_EQ(d->Bin(centres[k]), static_cast<int>(k));  // Bins ordered by mean.
    }
  }
}

TEST(Discretizer, ConstantValuesGiveOneBin) {
  auto d = Discretizer::Fit(std::vector<double>(30, 2.5), {});
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->bins(), 1);
  EXPECT_EQ(d->Bin(100), 0);
}

TEST(Discretizer, FewDistinctValuesCapTheCount) {
  std::vector<double> values;
  for (int i = 0; i < 60; ++i) values.push_back(i % 3);
  auto d = Discretizer::Fit(values, {});
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_LE(d->bins(), 3);
  EXPECT_GE(d->bins(), 2);
}

TEST(Discretizer, RejectsEmptyAndNonFiniteInput) {
  EXPECT_FALSE(Discretizer::Fit({}, {}).ok());
  EXPECT_FALSE(Discretizer::Fit({1, 2, std::nan("")}, {}).ok());
  DiscretizerOptions o;
  o.folds = 1;
  EXPECT_FALSE(Discretizer::Fit({1, 2, 3}, o).ok());
  EXPECT_FALSE(Discretizer::FromParams({0}, {0}, {1}).ok());  // Sigma 0.
}

}  // namespace
}  // namespace percept::bln
