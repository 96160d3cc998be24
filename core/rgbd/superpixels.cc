#include "core/rgbd/superpixels.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/slic.hpp>

#include "absl/strings/str_cat.h"
#include "core/rgbd/slic.h"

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
  const int w = labels.cols, h = labels.rows;
  std::vector<Region> regions(count);
  // Per region: sums of u, v, L, a, b, x, y, z and of the 6 products of x, y, z.
  constexpr int kSums = 14;
  std::vector<double> sums(static_cast<size_t>(count) * kSums, 0.0);
  // Distance to the region boundary: its maximum is the morphological centre.
  cv::Mat inside(labels.size(), CV_8U);
  for (int v = 0; v < h; ++v) {
    const int* row = labels.ptr<int>(v);
    const int* up = labels.ptr<int>(std::max(v - 1, 0));
    const int* down = labels.ptr<int>(std::min(v + 1, h - 1));
    uint8_t* in = inside.ptr<uint8_t>(v);
    const bool border_row = v == 0 || v + 1 == h;
    for (int u = 0; u < w; ++u) {
      const int l = row[u];
      const bool edge = border_row || u == 0 || u + 1 == w || row[u + 1] != l || row[u - 1] != l ||
                        up[u] != l || down[u] != l;
      in[u] = edge ? 0 : 255;
    }
  }
  cv::Mat distance;
  cv::distanceTransform(inside, distance, cv::DIST_L2, 3);
  std::vector<float> best(count, -1);
  for (int v = 0; v < h; ++v) {
    const int* row = labels.ptr<int>(v);
    const cv::Vec3f* c = lab.ptr<cv::Vec3f>(v);
    const cv::Vec3f* p = f.points.ptr<cv::Vec3f>(v);
    const float* d = distance.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const int l = row[u];
      double* a = &sums[static_cast<size_t>(l) * kSums];
      const double x = p[u][0], y = p[u][1], z = p[u][2];
      a[0] += u, a[1] += v;
      a[2] += c[u][0], a[3] += c[u][1], a[4] += c[u][2];
      a[5] += x, a[6] += y, a[7] += z;
      a[8] += x * x, a[9] += x * y, a[10] += x * z, a[11] += y * y, a[12] += y * z, a[13] += z * z;
      ++regions[l].pixels;
      if (d[u] > best[l]) {
        best[l] = d[u];
        regions[l].centre = {u, v};
      }
    }
  }
  for (int l = 0; l < count; ++l) {
    Region& r = regions[l];
    const double* a = &sums[static_cast<size_t>(l) * kSums];
    const double n = std::max(r.pixels, 1);
    r.centroid = Eigen::Vector2f(static_cast<float>(a[0] / n), static_cast<float>(a[1] / n));
    r.lab = Eigen::Vector3f(static_cast<float>(a[2] / n), static_cast<float>(a[3] / n),
                            static_cast<float>(a[4] / n));
    const Eigen::Vector3d mean(a[5] / n, a[6] / n, a[7] / n);
    r.point = mean.cast<float>();
    r.depth = r.point.z();
    Eigen::Matrix3d cov;
    cov << a[8], a[9], a[10], a[9], a[11], a[12], a[10], a[12], a[13];
    cov = cov / n - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d normal = es.eigenvectors().col(0);
    if (normal.dot(-mean) < 0) normal = -normal;
    r.normal = normal.cast<float>();
  }
  return regions;
}

// OpenCV contrib's SuperpixelSLIC on the same channels (the reference; image window only).
cv::Mat OpenCvSlic(const Frame& f, const cv::Mat& lab, const SlicOptions& o) {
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
  cv::Mat labels;
  slic->getLabels(labels);
  return labels;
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
  if (!(search_radius > 0)) return absl::InvalidArgumentError("search_radius: must be > 0");
  if (search_3d && opencv) {
    return absl::InvalidArgumentError("search_3d: OpenCV's SLIC searches the image window only");
  }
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
  Superpixels s;
  if (o.opencv) {
    s.labels = OpenCvSlic(f, lab, o);
    s.count = Relabel(s.labels);
  } else {
    // Per pixel [L, a, b, (m / S) z s] (equation (1)), or [L, a, b, k x, k y, k z] in metres.
    const int channels = o.metric ? 6 : 4;
    cv::Mat features(f.points.size(), CV_32FC(channels));
    const float kz = static_cast<float>(o.compactness / o.region_size * o.depth_scale);
    const float km = static_cast<float>(o.compactness / o.metric_size);
    for (int v = 0; v < features.rows; ++v) {
      const cv::Vec3f* c = lab.ptr<cv::Vec3f>(v);
      const cv::Vec3f* p = f.points.ptr<cv::Vec3f>(v);
      float* out = features.ptr<float>(v);
      for (int u = 0; u < features.cols; ++u, out += channels) {
        out[0] = c[u][0], out[1] = c[u][1], out[2] = c[u][2];
        if (o.metric) {
          out[3] = km * p[u][0], out[4] = km * p[u][1], out[5] = km * p[u][2];
        } else {
          out[3] = kz * p[u][2];
        }
      }
    }
    SlicKernelOptions k;
    k.step = o.region_size;
    const double ratio = o.compactness / o.region_size;
    k.pixel_weight = o.metric ? 0.0 : ratio * ratio;
    k.iterations = o.iterations;
    k.min_pixels = o.region_size * o.region_size * o.min_element_percent / 100;
    k.search_radius = o.search_3d ? o.search_radius : 0.0;
    s.labels = SlicCluster(features, o.search_3d ? f.points : cv::Mat(), k, &s.count);
  }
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
