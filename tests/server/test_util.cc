#include "tests/server/test_util.h"

#include "core/cloud/proto_convert.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/features/point_features.h"

namespace percept::server::testing {
namespace fs = std::filesystem;

// Request and job lines would drown the test output; warnings still show.
const bool kQuietLogs = [] {
  spdlog::set_level(spdlog::level::warn);
  return true;
}();

TempDir::TempDir() {
  std::random_device random;
  path_ = fs::temp_directory_path() / absl::StrCat("percept-server-test-", random(), random());
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

cloud::PointCloud TwoPlanes(uint64_t seed, double spacing, int32_t floor_label,
                            int32_t wall_label) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> jitter(-0.2f * spacing, 0.2f * spacing);
  struct Sample {
    float x, y, z;
    int32_t label;
  };
  std::vector<Sample> samples;
  const int steps = static_cast<int>(std::lround(2.0 / spacing));
  for (int i = 0; i < steps; ++i) {
    for (int j = 0; j < steps; ++j) {
      const float u = static_cast<float>(i * spacing), v = static_cast<float>(j * spacing);
      samples.push_back({u + jitter(rng), v + jitter(rng), 0.002f * jitter(rng), floor_label});
      samples.push_back(
          {1.5f + 0.002f * jitter(rng), v + jitter(rng), u + jitter(rng), wall_label});
    }
  }
  cloud::PointCloud cloud = cloud::MakeCloud(static_cast<uint32_t>(samples.size()), 1,
                                             {{"x", cloud::DataType::kFloat32},
                                              {"y", cloud::DataType::kFloat32},
                                              {"z", cloud::DataType::kFloat32},
                                              {"label", cloud::DataType::kInt32}});
  for (size_t i = 0; i < samples.size(); ++i) {
    std::memcpy(cloud.PointData(i), &samples[i], sizeof(Sample));
  }
  cloud.is_dense = true;
  return cloud;
}

v1::PointCloud Message(const cloud::PointCloud& cloud) {
  v1::PointCloud message;
  cloud::ToProto(cloud, &message);
  return message;
}

void MakeAllNaN(cloud::PointCloud& cloud) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (size_t i = 0; i < cloud.size(); ++i) {
    for (const char* name : {"x", "y", "z"}) {
      std::memcpy(cloud.PointData(i) + cloud.FindField(name)->offset, &nan, sizeof(float));
    }
  }
  cloud.is_dense = false;
}

v1::Model TinyPointwiseModel(int classes) {
  v1::Model model;
  model.mutable_info()->set_kind(v1::POINTWISE);
  for (int k = 0; k < classes; ++k) {
    const std::string name = absl::StrCat("c", k);
    model.mutable_info()->add_class_names(name);
    auto* c = model.mutable_label_map()->add_classes();
    c->set_name(name);
    c->add_source_ids(k);
  }
  const features::FeatureOptions options;
  const int dim = features::FeatureDim(options);
  auto* params = model.mutable_pointwise();
  features::ToProto(options, params->mutable_features());
  params->set_feature_dim(dim);
  for (int d = 0; d < dim; ++d) {
    params->add_feature_mean(0);
    params->add_feature_scale(1);
  }
  for (int w = 0; w < classes * (dim + 1); ++w) params->add_weights(0);
  return model;
}

void WriteFile(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  ASSERT_TRUE(out.good()) << path;
}

std::map<std::string, double> ParseMetrics(const std::string& text) {
  std::map<std::string, double> samples;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    if (line.empty() || line[0] == '#') continue;
    const size_t space = line.rfind(' ');
    double value = 0;
    if (space != absl::string_view::npos && absl::SimpleAtod(line.substr(space + 1), &value)) {
      samples[std::string(line.substr(0, space))] = value;
    }
  }
  return samples;
}

}  // namespace percept::server::testing
