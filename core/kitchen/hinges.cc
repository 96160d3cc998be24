#include "core/kitchen/hinges.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace percept::kitchen {

std::optional<DetectedHinge> EstimateHinge(const RegionGeometry& face,
                                           const Eigen::Vector3f& normal,
                                           const std::vector<const DetectedFixture*>& fixtures,
                                           int region_index, double depth, bool along_handle) {
  const DetectedFixture* handle = nullptr;
  for (const auto* f : fixtures) {
    if (f->kind == DetectedFixture::Kind::kHandle && (!handle || f->size > handle->size))
      handle = f;
  }
  if (!handle) return std::nullopt;
  const float a = face.u.dot(handle->position), b = face.v.dot(handle->position);
  // Distances from the handle to the left, right, bottom and top edges.
  std::array<float, 4> edge = {a - face.u_min, face.u_max - a, b - face.v_min, face.v_max - b};
  if (along_handle) {
    // The bar along v (vertical): the left and right edges; along u: the
    // bottom and top.
    const bool vertical_bar =
        std::abs(handle->axis.dot(face.v)) >= std::abs(handle->axis.dot(face.u));
    const float inf = std::numeric_limits<float>::infinity();
    if (vertical_bar) {
      edge[2] = edge[3] = inf;
    } else {
      edge[0] = edge[1] = inf;
    }
  }
  const int nearest = static_cast<int>(std::min_element(edge.begin(), edge.end()) - edge.begin());
  static const std::array<const char*, 4> kOpposite = {"right", "left", "top", "bottom"};
  DetectedHinge h;
  h.region = region_index;
  h.side = kOpposite[nearest];
  const float mid_a = (face.u_min + face.u_max) / 2, mid_b = (face.v_min + face.v_max) / 2;
  switch (nearest) {
    case 0:
      h.point = face.At(face.u_max, mid_b);
      h.axis = face.v;
      break;
    case 1:
      h.point = face.At(face.u_min, mid_b);
      h.axis = face.v;
      break;
    case 2:
      h.point = face.At(mid_a, face.v_max);
      h.axis = face.u;
      break;
    default:
      h.point = face.At(mid_a, face.v_min);
      h.axis = face.u;
      break;
  }
  h.point -= normal * static_cast<float>(depth);
  return h;
}

}  // namespace percept::kitchen
