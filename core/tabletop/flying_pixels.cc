#include "core/tabletop/flying_pixels.h"

#include <cmath>

namespace percept::tabletop {

std::vector<char> FlyingPixels(const cloud::Points& points, uint32_t width, uint32_t height,
                               const Eigen::Vector3f& origin, double jump) {
  std::vector<char> flying(points.size(), 0);
  if (points.size() != static_cast<size_t>(width) * height) return flying;
  std::vector<float> range(points.size(), std::nanf(""));
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].allFinite()) range[i] = (points[i] - origin).norm();
  }
  const int offsets[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
  for (uint32_t y = 1; y + 1 < height; ++y) {
    for (uint32_t x = 1; x + 1 < width; ++x) {
      const size_t i = static_cast<size_t>(y) * width + x;
      const float r = range[i];
      if (!std::isfinite(r)) continue;
      for (const auto& o : offsets) {
        const float a = range[(y + o[1]) * width + (x + o[0])];
        const float b = range[(y - o[1]) * width + (x - o[0])];
        if (!std::isfinite(a) || !std::isfinite(b)) continue;
        const float nearer = std::min(a, b), farther = std::max(a, b);
        if (r - nearer > jump && farther - r > jump) {
          flying[i] = 1;
          break;
        }
      }
    }
  }
  return flying;
}

}  // namespace percept::tabletop
