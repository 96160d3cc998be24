#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "core/cloud/io.h"
#include "core/cloud/text_scanner.h"

namespace percept::cloud {
namespace {

struct OaklandPoint {
  float x, y, z;
  int32_t label;
  float confidence;
};

bool ParseLine(internal::TextScanner& scanner, OaklandPoint& p) {
  return scanner.Next(p.x) && scanner.Next(p.y) && scanner.Next(p.z) && scanner.Next(p.label) &&
         scanner.Next(p.confidence) && scanner.AtLineEnd();
}

}  // namespace

absl::StatusOr<PointCloud> ReadOakland(const std::string& path) {
  absl::StatusOr<std::string> text = internal::ReadFileText(path);
  if (!text.ok()) return text.status();
  std::vector<OaklandPoint> points;
  points.reserve(text->size() / 24);
  internal::TextScanner scanner(*text);
  while (scanner.NextLine()) {
    OaklandPoint& p = points.emplace_back();
    if (!ParseLine(scanner, p)) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ":", scanner.line_number(), ": expected 'x y z label confidence'"));
    }
  }
  PointCloud cloud = MakeCloud(static_cast<uint32_t>(points.size()), 1,
                               {{"x", DataType::kFloat32},
                                {"y", DataType::kFloat32},
                                {"z", DataType::kFloat32},
                                {"label", DataType::kInt32},
                                {"confidence", DataType::kFloat32}});
  static_assert(sizeof(OaklandPoint) == 20);
  if (!points.empty()) std::memcpy(cloud.data.data(), points.data(), cloud.data.size());
  cloud.is_dense = true;
  for (const OaklandPoint& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) cloud.is_dense = false;
  }
  return cloud;
}

}  // namespace percept::cloud
