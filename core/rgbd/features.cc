#include "core/rgbd/features.h"

#include <cmath>

#include <pcl/features/fpfh_omp.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace percept::rgbd {

cv::Mat AppearanceFeatures(const Frame& f, const Superpixels& s, const FeatureOptions& o) {
  cv::Mat gray;
  cv::cvtColor(f.color, gray, cv::COLOR_BGR2GRAY);
  std::vector<cv::KeyPoint> keypoints;
  keypoints.reserve(s.regions.size());
  for (size_t i = 0; i < s.regions.size(); ++i) {
    const auto& c = s.regions[i].centre;
    keypoints.emplace_back(cv::Point2f(static_cast<float>(c.x()), static_cast<float>(c.y())),
                           static_cast<float>(o.sift_size), 0.f, 0.f, 0, static_cast<int>(i));
  }
  cv::Mat sift;
  cv::SIFT::create()->compute(gray, keypoints, sift);
  cv::Mat out = cv::Mat::zeros(static_cast<int>(s.regions.size()), kAppearanceDim, CV_32F);
  for (int k = 0; k < sift.rows && k < static_cast<int>(keypoints.size()); ++k) {
    const int i = keypoints[k].class_id;
    cv::Mat row = out.row(i).colRange(0, 128);
    sift.row(k).copyTo(row);
    const double norm = cv::norm(row);
    if (norm > 0) row /= norm;
  }
  for (size_t i = 0; i < s.regions.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      out.at<float>(static_cast<int>(i), 128 + c) =
          static_cast<float>(s.regions[i].lab[c] / 100.0 * o.lab_weight);
    }
  }
  return out;
}

cv::Mat ShapeFeatures(const Frame& f, const Superpixels& s, const FeatureOptions& o) {
  const int stride = o.surface_stride;
  auto surface = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  surface->width = static_cast<uint32_t>((f.width() + stride - 1) / stride);
  surface->height = static_cast<uint32_t>((f.height() + stride - 1) / stride);
  surface->resize(static_cast<size_t>(surface->width) * surface->height);
  surface->is_dense = true;
  for (uint32_t v = 0; v < surface->height; ++v) {
    for (uint32_t u = 0; u < surface->width; ++u) {
      const cv::Vec3f p =
          f.points.at<cv::Vec3f>(static_cast<int>(v) * stride, static_cast<int>(u) * stride);
      surface->at(u, v).getVector3fMap() = Eigen::Vector3f(p[0], p[1], p[2]);
    }
  }
  auto normals = std::make_shared<pcl::PointCloud<pcl::Normal>>();
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.AVERAGE_3D_GRADIENT);
  ne.setMaxDepthChangeFactor(0.05f);
  ne.setNormalSmoothingSize(4.0f);
  ne.setInputCloud(surface);
  ne.compute(*normals);
  // Points without a normal (depth edges) get the viewing direction so FPFH stays finite.
  for (size_t i = 0; i < normals->size(); ++i) {
    auto& n = (*normals)[i];
    if (!std::isfinite(n.normal_x)) {
      const Eigen::Vector3f d = -(*surface)[i].getVector3fMap().normalized();
      n.normal_x = d.x(), n.normal_y = d.y(), n.normal_z = d.z();
    }
  }
  auto centres = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& r : s.regions) {
    const cv::Vec3f p = f.points.at<cv::Vec3f>(r.centre.y(), r.centre.x());
    pcl::PointXYZ q;
    q.getVector3fMap() = Eigen::Vector3f(p[0], p[1], p[2]);
    centres->push_back(q);
  }
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  // Two OpenMP threads: the critical path of the features (SIFT runs beside it).
  pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fpfh(2);
  fpfh.setInputCloud(centres);
  fpfh.setSearchSurface(surface);
  fpfh.setInputNormals(normals);
  fpfh.setSearchMethod(tree);
  fpfh.setRadiusSearch(o.shape_radius);
  pcl::PointCloud<pcl::FPFHSignature33> signatures;
  fpfh.compute(signatures);
  cv::Mat out = cv::Mat::zeros(static_cast<int>(s.regions.size()), kShapeDim, CV_32F);
  for (size_t i = 0; i < signatures.size() && i < s.regions.size(); ++i) {
    double sum = 0;
    for (int k = 0; k < kShapeDim; ++k) {
      const float h = signatures[i].histogram[k];
      if (std::isfinite(h)) sum += h;
    }
    if (!(sum > 0)) continue;
    for (int k = 0; k < kShapeDim; ++k) {
      const float h = signatures[i].histogram[k];
      out.at<float>(static_cast<int>(i), k) = std::isfinite(h) ? static_cast<float>(h / sum) : 0.f;
    }
  }
  return out;
}

absl::Status FeatureOptions::Validate() const {
  if (!(sift_size > 1)) return absl::InvalidArgumentError("sift_size: must be > 1 pixel");
  if (!(lab_weight >= 0)) return absl::InvalidArgumentError("lab_weight: must be >= 0");
  if (!(shape_radius > 0)) return absl::InvalidArgumentError("shape_radius: must be > 0");
  if (surface_stride < 1) return absl::InvalidArgumentError("surface_stride: must be >= 1");
  return absl::OkStatus();
}

absl::StatusOr<RegionFeatures> ComputeRegionFeatures(const Frame& f, const Superpixels& s,
                                                     const FeatureOptions& o) {
  if (auto st = o.Validate(); !st.ok()) return st;
  if (s.labels.size() != f.color.size()) {
    return absl::InvalidArgumentError("superpixels: label image size differs from the frame");
  }
  RegionFeatures r;
  // The halves are independent: one thread each.
  cv::parallel_for_(cv::Range(0, 2), [&](const cv::Range& range) {
    for (int half = range.start; half < range.end; ++half) {
      if (half == 0) {
        r.appearance = AppearanceFeatures(f, s, o);
      } else {
        r.shape = ShapeFeatures(f, s, o);
      }
    }
  });
  return r;
}

}  // namespace percept::rgbd
