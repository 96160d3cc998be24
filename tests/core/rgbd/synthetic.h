// Small synthetic RGB-D frames for the tests of core/rgbd.
#pragma once

#include <cmath>
#include <functional>
#include <limits>

#include "core/rgbd/frame.h"

namespace percept::rgbd::testing {

// A w x h frame with fx = fy = 500, principal point at the centre, colour and
// depth (metres; NaN = hole) given per pixel.
inline Frame SyntheticFrame(int w, int h, const std::function<cv::Vec3b(int, int)>& color,
                            const std::function<float(int, int)>& depth) {
  Frame f;
  f.intrinsics = {500, 500, w / 2.0, h / 2.0};
  f.color.create(h, w, CV_8UC3);
  f.points.create(h, w, CV_32FC3);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      f.color.at<cv::Vec3b>(v, u) = color(u, v);
      const float z = depth(u, v);
      f.points.at<cv::Vec3f>(v, u) = std::isfinite(z)
                                         ? cv::Vec3f(static_cast<float>((u - w / 2.0) * z / 500),
                                                     static_cast<float>((v - h / 2.0) * z / 500), z)
                                         : cv::Vec3f::all(std::numeric_limits<float>::quiet_NaN());
    }
  }
  return f;
}

}  // namespace percept::rgbd::testing
