#include "core/rgbd/superpixels.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/slic.hpp>

#include "absl/strings/str_cat.h"

namespace percept::rgbd {
namespace {

cv::Mat LabImage(const cv::Mat& bgr) {
  cv::Mat f, lab;
  bgr.convertTo(f, CV_32FC3, 1.0 / 255);
  cv::cvtColor(f, lab, cv::COLOR_BGR2Lab);  // L 0..100, a, b about -127..127.
  return lab;
}

// Compacts labels to 0..count-1; returns count.
int Relabel(cv::Mat& labels) {
  double max_label = 0;
  cv::minMaxLoc(labels, nullptr, &max_label);
  std::vector<int> map(static_cast<size_t>(max_label) + 1, -1);
  int count = 0;
  for (int v = 0; v < labels.rows; ++v) {
    int* row = labels.ptr<int>(v);
    for (int u = 0; u < labels.cols; ++u) {
      int& m = map[row[u]];
      if (m < 0) m = count++;
      row[u] = m;
    }
  }
  return count;
}

std::vector<Region> RegionStats(const Frame& f, const cv::Mat& lab, const cv::Mat& labels,
                                int count) {
  std::vector<Region> regions(count);
  std::vector<Eigen::Matrix3d> scatter(count, Eigen::Matrix3d::Zero());
  std::vector<Eigen::Vector3d> sum(count, Eigen::Vector3d::Zero());
  // Distance to the region boundary: its maximum is the morphological centre.
  cv::Mat inside(labels.size(), CV_8U, cv::Scalar(255));
  for (int v = 0; v < labels.rows; ++v) {
    for (int u = 0; u < labels.cols; ++u) {
      const int l = labels.at<int>(v, u);
      const bool edge = u == 0 || v == 0 || u + 1 == labels.cols || v + 1 == labels.rows ||
                        labels.at<int>(v, u + 1) != l || labels.at<int>(v + 1, u) != l ||
                        labels.at<int>(v, u - 1) != l || labels.at<int>(v - 1, u) != l;
      if (edge) inside.at<uint8_t>(v, u) = 0;
    }
  }
  cv::Mat distance;
  cv::distanceTransform(inside, distance, cv::DIST_L2, 3);
  std::vector<float> best(count, -1);
  for (int v = 0; v < labels.rows; ++v) {
    for (int u = 0; u < labels.cols; ++u) {
      const int l = labels.at<int>(v, u);
      Region& r = regions[l];
      ++r.pixels;
      r.centroid += Eigen::Vector2f(static_cast<float>(u), static_cast<float>(v));
      const cv::Vec3f c = lab.at<cv::Vec3f>(v, u);
      r.lab += Eigen::Vector3f(c[0], c[1], c[2]);
      const cv::Vec3f p = f.points.at<cv::Vec3f>(v, u);
      const Eigen::Vector3d q(p[0], p[1], p[2]);
      sum[l] += q;
      scatter[l] += q * q.transpose();
      const float d = distance.at<float>(v, u);
      if (d > best[l]) {
        best[l] = d;
        r.centre = {u, v};
      }
    }
  }
  for (int l = 0; l < count; ++l) {
    Region& r = regions[l];
    const double n = std::max(r.pixels, 1);
    r.centroid /= static_cast<float>(n);
    r.lab /= static_cast<float>(n);
    const Eigen::Vector3d mean = sum[l] / n;
    r.point = mean.cast<float>();
    r.depth = r.point.z();
    const Eigen::Matrix3d cov = scatter[l] / n - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d normal = es.eigenvectors().col(0);
    if (normal.dot(-mean) < 0) normal = -normal;
    r.normal = normal.cast<float>();
  }
  return regions;
}

}  // namespace

absl::Status SlicOptions::Validate() const {
  if (region_size < 2) return absl::InvalidArgumentError("region_size: must be >= 2 pixels");
  if (!(compactness > 0)) return absl::InvalidArgumentError("compactness: must be > 0");
  if (!(depth_scale >= 0)) return absl::InvalidArgumentError("depth_scale: must be >= 0");
  if (iterations < 1) return absl::InvalidArgumentError("iterations: must be >= 1");
  if (min_element_percent < 0 || min_element_percent > 100) {
    return absl::InvalidArgumentError("min_element_percent: must be in [0, 100]");
  }
  if (!(metric_size > 0)) return absl::InvalidArgumentError("metric_size: must be > 0");
  return absl::OkStatus();
}

absl::StatusOr<Superpixels> Oversegment(const Frame& f, const SlicOptions& o) {
  if (auto st = o.Validate(); !st.ok()) return st;
  if (f.color.empty() || f.points.size() != f.color.size() || f.points.type() != CV_32FC3) {
    return absl::InvalidArgumentError("frame: colour and points must have the same size");
  }
  if (f.width() < 2 * o.region_size || f.height() < 2 * o.region_size) {
    return absl::InvalidArgumentError(absl::StrCat(
        "frame: ", f.width(), "x", f.height(), " is too small for region_size ", o.region_size));
  }
  if (f.ValidDepthPixels() != f.width() * f.height()) {
    return absl::InvalidArgumentError("frame: every pixel needs a point (fill the holes first)");
  }
  const cv::Mat lab = LabImage(f.color);
  std::vector<cv::Mat> channels;
  cv::split(lab, channels);
  std::vector<cv::Mat> xyz;
  cv::split(f.points, xyz);
  float ruler = static_cast<float>(o.compactness);
  if (o.metric) {
    const double k = o.compactness / o.metric_size;
    for (auto& c : xyz) channels.push_back(c * k);
    ruler = 1e-3f;  // (S / ruler)^2 huge: no pixel-distance term.
  } else {
    channels.push_back(xyz[2] * (o.compactness / o.region_size * o.depth_scale));
  }
  cv::Mat stacked;
  cv::merge(channels, stacked);
  auto slic = cv::ximgproc::createSuperpixelSLIC(stacked, cv::ximgproc::SLIC, o.region_size, ruler);
  slic->iterate(o.iterations);
  if (o.min_element_percent > 0) slic->enforceLabelConnectivity(o.min_element_percent);
  Superpixels s;
  slic->getLabels(s.labels);
  s.count = Relabel(s.labels);
  s.regions = RegionStats(f, lab, s.labels, s.count);
  s.edges = RegionAdjacency(s.labels);
  return s;
}

std::vector<std::pair<int, int>> RegionAdjacency(const cv::Mat& labels) {
  std::vector<std::pair<int, int>> edges;
  for (int v = 0; v < labels.rows; ++v) {
    const int* row = labels.ptr<int>(v);
    const int* below = v + 1 < labels.rows ? labels.ptr<int>(v + 1) : nullptr;
    for (int u = 0; u < labels.cols; ++u) {
      if (u + 1 < labels.cols && row[u] != row[u + 1]) {
        edges.emplace_back(std::min(row[u], row[u + 1]), std::max(row[u], row[u + 1]));
      }
      if (below && row[u] != below[u]) {
        edges.emplace_back(std::min(row[u], below[u]), std::max(row[u], below[u]));
      }
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

std::vector<std::pair<int, int>> RegionNeighbours3d(const std::vector<Region>& regions,
                                                    double radius) {
  // Sort by x so that the pair scan stops early; regions are ~1-2 k.
  std::vector<int> order(regions.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return regions[a].point.x() < regions[b].point.x(); });
  const float r2 = static_cast<float>(radius * radius);
  std::vector<std::pair<int, int>> edges;
  for (size_t a = 0; a < order.size(); ++a) {
    for (size_t b = a + 1; b < order.size(); ++b) {
      const Region &p = regions[order[a]], &q = regions[order[b]];
      if (q.point.x() - p.point.x() > radius) break;
      if ((p.point - q.point).squaredNorm() <= r2) {
        edges.emplace_back(std::min(order[a], order[b]), std::max(order[a], order[b]));
      }
    }
  }
  std::sort(edges.begin(), edges.end());
  return edges;
}

}  // namespace percept::rgbd
