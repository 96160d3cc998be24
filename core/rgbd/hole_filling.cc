#include "core/rgbd/hole_filling.h"

#include <cmath>
#include <vector>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <opencv2/imgproc.hpp>

namespace percept::rgbd {
namespace {

// Push-pull: averages of the known depths on a pyramid, pulled back into the holes.
cv::Mat PushPull(const cv::Mat& depth, const cv::Mat& known) {
  cv::Mat z = depth.clone(), w;
  known.convertTo(w, CV_32F, 1.0 / 255);
  z.setTo(0, known == 0);
  if (static_cast<size_t>(cv::countNonZero(known)) == known.total()) return z;
  cv::Mat zs = z.mul(w);
  cv::Mat small_z, small_w;
  cv::resize(zs, small_z, cv::Size((z.cols + 1) / 2, (z.rows + 1) / 2), 0, 0, cv::INTER_AREA);
  cv::resize(w, small_w, small_z.size(), 0, 0, cv::INTER_AREA);
  cv::Mat small_known = small_w > 0;
  cv::Mat mean;
  cv::divide(small_z, cv::max(small_w, 1e-9), mean);
  if (small_z.cols > 1 || small_z.rows > 1) mean = PushPull(mean, small_known);
  cv::Mat up;
  cv::resize(mean, up, z.size(), 0, 0, cv::INTER_LINEAR);
  up.copyTo(z, known == 0);
  return z;
}

}  // namespace

absl::Status HoleFillingOptions::Validate() const {
  if (!(color_sigma > 0)) return absl::InvalidArgumentError("color_sigma: must be > 0");
  if (!(min_weight > 0 && min_weight <= 1)) {
    return absl::InvalidArgumentError("min_weight: must be in (0, 1]");
  }
  if (max_iterations < 1) return absl::InvalidArgumentError("max_iterations: must be >= 1");
  if (!(tolerance > 0)) return absl::InvalidArgumentError("tolerance: must be > 0");
  return absl::OkStatus();
}

absl::StatusOr<FilledFrame> FillDepthHoles(const Frame& frame, const HoleFillingOptions& o) {
  if (auto st = o.Validate(); !st.ok()) return st;
  const int w = frame.width(), h = frame.height();
  if (w == 0 || h == 0 || frame.points.size() != frame.color.size()) {
    return absl::InvalidArgumentError("frame: colour and points must have the same size");
  }
  cv::Mat depth(h, w, CV_32F), known(h, w, CV_8U);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float z = frame.points.at<cv::Vec3f>(v, u)[2];
      const bool ok = std::isfinite(z) && z > 0;
      depth.at<float>(v, u) = ok ? z : 0.f;
      known.at<uint8_t>(v, u) = ok ? 255 : 0;
    }
  }
  const int valid = cv::countNonZero(known);
  if (valid == 0) return absl::InvalidArgumentError("no depth: every pixel lacks a measurement");
  FilledFrame out;
  out.frame = frame;
  out.frame.points = frame.points.clone();
  out.filled = 255 - known;
  out.holes = static_cast<int>(known.total()) - valid;
  if (out.holes == 0) return out;

  // Unknown index per hole pixel.
  std::vector<int> unknown(static_cast<size_t>(w) * h, -1);
  std::vector<int> pixel_of;
  for (int i = 0; i < w * h; ++i) {
    if (known.data[i] == 0) {
      unknown[i] = static_cast<int>(pixel_of.size());
      pixel_of.push_back(i);
    }
  }
  cv::Mat color;
  frame.color.convertTo(color, CV_32FC3, 1.0 / 255);
  const double inv = 1.0 / (2 * o.color_sigma * o.color_sigma);
  const int n = static_cast<int>(pixel_of.size());
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<size_t>(n) * 5);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int k = 0; k < n; ++k) {
    const int i = pixel_of[k], u = i % w, v = i / w;
    const cv::Vec3f ci = color.at<cv::Vec3f>(v, u);
    double diagonal = 0;
    for (int e = 0; e < 4; ++e) {
      const int uu = u + du[e], vv = v + dv[e];
      if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
      const cv::Vec3f d = color.at<cv::Vec3f>(vv, uu) - ci;
      const double weight = std::max(std::exp(-d.dot(d) * inv), o.min_weight);
      diagonal += weight;
      const int j = vv * w + uu;
      if (unknown[j] >= 0) {
        triplets.emplace_back(k, unknown[j], -weight);
      } else {
        rhs[k] += weight * depth.at<float>(vv, uu);
      }
    }
    triplets.emplace_back(k, k, diagonal);
  }
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(triplets.begin(), triplets.end());
  const cv::Mat guess = PushPull(depth, known);
  Eigen::VectorXd x0(n);
  for (int k = 0; k < n; ++k) x0[k] = guess.at<float>(pixel_of[k] / w, pixel_of[k] % w);
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
  cg.setMaxIterations(o.max_iterations);
  cg.setTolerance(o.tolerance);
  cg.compute(a);
  const Eigen::VectorXd z = cg.solveWithGuess(rhs, x0);
  out.iterations = static_cast<int>(cg.iterations());
  const Intrinsics& in = frame.intrinsics;
  for (int k = 0; k < n; ++k) {
    const int u = pixel_of[k] % w, v = pixel_of[k] / w;
    const double zk = std::isfinite(z[k]) && z[k] > 0 ? z[k] : x0[k];
    out.frame.points.at<cv::Vec3f>(v, u) =
        cv::Vec3f(static_cast<float>((u - in.cx) * zk / in.fx),
                  static_cast<float>((v - in.cy) * zk / in.fy), static_cast<float>(zk));
  }
  return out;
}

}  // namespace percept::rgbd
