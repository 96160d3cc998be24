// Helpers of the core/cloud tests: temp dirs, the shared data folder, and a
// cloud with one field of every datatype.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "core/cloud/point_cloud.h"

namespace percept::cloud::testing {

// A fresh directory under testing::TempDir(), removed when the test ends.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

 private:
  std::filesystem::path dir_;
};

// $PERCEPT_SHARED_DATA/<sub> when the variable is set and the folder exists.
std::optional<std::filesystem::path> SharedData(const std::string& sub);

// Skips the current test when the shared data folder `sub` is unavailable.
#define PERCEPT_REQUIRE_SHARED_DATA(var, sub)                                           \
  const auto var##_opt = ::percept::cloud::testing::SharedData(sub);                    \
  if (!var##_opt) {                                                                     \
    GTEST_SKIP() << "PERCEPT_SHARED_DATA is unset or has no " << (sub) << "; skipping"; \
  }                                                                                     \
  const std::filesystem::path var = *var##_opt

// 5 x 3 organized cloud with row padding: x y z float32 and one field of
// every other datatype, all filled with distinct values (NaN in x of point 4).
PointCloud AllTypesCloud();

// Byte-wise equal point values and equal field names/types/counts
// (offsets and padding may differ).
void ExpectSameContent(const PointCloud& expected, const PointCloud& actual);

}  // namespace percept::cloud::testing
