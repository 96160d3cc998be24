#include "core/tabletop/features.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <pcl/features/normal_3d.h>
#include <pcl/octree/octree_pointcloud_pointvector.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"

namespace percept::tabletop {
namespace {

constexpr double kDegree = M_PI / 180.0;
using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

// Point normals on at most 3000 of an object's points (every stride-th).
struct SurfaceNormals {
  std::vector<Eigen::Vector3f> points, normals;  // Normals unit, or empty: too few points.
};

SurfaceNormals EstimateNormals(const cloud::Points& points, const std::vector<uint32_t>& indices,
                               int k) {
  const size_t stride = std::max<size_t>(1, indices.size() / 3000);
  PclCloud::Ptr thin(new PclCloud);
  for (size_t i = 0; i < indices.size(); i += stride) {
    const auto& p = points[indices[i]];
    thin->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  SurfaceNormals out;
  if (static_cast<int>(thin->size()) <= k) return out;
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(thin);
  ne.setSearchMethod(
      pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>(false)));
  ne.setKSearch(k);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  for (size_t j = 0; j < thin->size(); ++j) {
    const Eigen::Vector3f n = normals[j].getNormalVector3fMap();
    if (!n.allFinite() || !(n.norm() > 0)) continue;
    out.points.push_back((*thin)[j].getVector3fMap());
    out.normals.push_back(n.normalized());
  }
  return out;
}

// Mean angle (degrees) of the normals to the table normal.
double NormalAngle(const SurfaceNormals& s, const Eigen::Vector3f& table_normal) {
  double sum = 0;
  for (const auto& n : s.normals) {
    sum += std::acos(std::min(1.0f, std::abs(n.dot(table_normal)))) / kDegree;
  }
  return s.normals.empty() ? 0 : sum / static_cast<double>(s.normals.size());
}

// Base area and volume from the octree leaves over the table projection.
void Footprint(const cloud::Points& points, const std::vector<uint32_t>& indices,
               const Segmentation& seg, double leaf, std::map<std::string, double>* a) {
  const Eigen::Vector3f u = seg.normal.unitOrthogonal(), v = seg.normal.cross(u);
  PclCloud::Ptr projected(new PclCloud);
  std::vector<float> heights;
  for (uint32_t i : indices) {
    const auto& p = points[i];
    projected->push_back(pcl::PointXYZ(u.dot(p), v.dot(p), 0));
    heights.push_back(seg.Height(p));
  }
  pcl::octree::OctreePointCloudPointVector<pcl::PointXYZ> octree(leaf);
  octree.setInputCloud(projected);
  octree.addPointsFromInputCloud();
  double area = 0, volume = 0;
  for (auto it = octree.leaf_depth_begin(); it != octree.leaf_depth_end(); ++it) {
    std::vector<int> in_leaf;
    it.getLeafContainer().getPointIndices(in_leaf);
    float top = 0;
    for (int i : in_leaf) top = std::max(top, heights[i]);
    area += leaf * leaf;
    volume += leaf * leaf * top;
  }
  (*a)["base_area"] = area;
  (*a)["volume"] = volume;
  (*a)["density"] = volume > 0 ? static_cast<double>(indices.size()) / (volume * 1000) : 0;
}

void Shape(const cloud::Points& points, const std::vector<uint32_t>& indices,
           std::map<std::string, double>* a) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (uint32_t i : indices) mean += points[i].cast<double>();
  mean /= static_cast<double>(indices.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (uint32_t i : indices) {
    const Eigen::Vector3d d = points[i].cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::Vector3d ev =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov / indices.size()).eigenvalues();
  const Eigen::Vector3d s = ev.cwiseMax(0).cwiseSqrt();  // Ascending.
  const double total = std::max(s.sum(), 1e-12);
  (*a)["longness"] = s[2] / total;
  (*a)["wideness"] = s[1] / total;
  (*a)["thickness"] = s[0] / total;
}

void Heights(const cloud::Points& points, const ObjectCandidate& object, const Segmentation& seg,
             std::map<std::string, double>* a) {
  double max_h = -1e9, sum = 0;
  size_t above = 0, below = 0, near = 0, shadow = 0;
  for (uint32_t i : object.indices) {
    const double h = seg.Height(points[i]);
    max_h = std::max(max_h, h);
    sum += h;
    above += h > 0;
    below += h < 0;
    near += seg.roles[i] == PointRole::kNear;
    shadow += seg.roles[i] == PointRole::kShadow;
  }
  const double n = static_cast<double>(object.indices.size());
  (*a)["max_height"] = max_h;
  // A low-confidence region's points are displaced: its rays give the height.
  if (std::isfinite(object.ray_height)) (*a)["ray_height"] = object.ray_height;
  (*a)["mean_height"] = sum / n;
  (*a)["above_share"] = above / n;
  (*a)["below_share"] = below / n;
  (*a)["near_share"] = near / n;
  (*a)["shadow_share"] = shadow / n;
  int counts[5] = {0, 0, 0, 0, 0};
  for (const auto& c : object.components) ++counts[static_cast<int>(c.role)];
  (*a)["outside_components"] = counts[static_cast<int>(PointRole::kOutside)];
  (*a)["near_components"] = counts[static_cast<int>(PointRole::kNear)];
  (*a)["shadow_components"] = counts[static_cast<int>(PointRole::kShadow)];
}

// Share of the side points (heights between a quarter and 0.6 of the
// object's top; normals within 45 degrees of horizontal) whose normal's
// azimuth lies within 15 degrees of one of two perpendicular directions,
// those chosen (3-degree steps) to cover the most: a box's faces give about
// 0.9, a cylinder's curved side (mug, bottle) about 0.45.
void FacetShare(const SurfaceNormals& s, const Segmentation& seg,
                std::map<std::string, double>* a) {
  float top = 0;
  for (const auto& p : s.points) top = std::max(top, seg.Height(p));
  if (!(top > 0.03f)) return;
  const Eigen::Vector3f u = seg.normal.unitOrthogonal(), v = seg.normal.cross(u);
  std::vector<float> azimuths;  // Degrees modulo 90.
  for (size_t j = 0; j < s.points.size(); ++j) {
    const float h = seg.Height(s.points[j]);
    if (h < 0.25f * top || h > 0.6f * top) continue;
    const float x = u.dot(s.normals[j]), y = v.dot(s.normals[j]);
    if (std::hypot(x, y) < std::sqrt(0.5f)) continue;
    azimuths.push_back(std::fmod(std::atan2(y, x) / static_cast<float>(kDegree) + 360.f, 90.f));
  }
  if (azimuths.size() < 10) return;
  size_t best = 0;
  for (int centre = 0; centre < 90; centre += 3) {
    const auto near = [&](float az) {
      const float d = std::abs(az - static_cast<float>(centre));
      return std::min(d, 90.f - d) <= 15.f;
    };
    best =
        std::max(best, static_cast<size_t>(std::count_if(azimuths.begin(), azimuths.end(), near)));
  }
  (*a)["facet_share"] = static_cast<double>(best) / static_cast<double>(azimuths.size());
}

// The k-th smallest of `v` (reorders it).
float KthSmallest(std::vector<float>& v, size_t k) {
  const auto at = v.begin() + static_cast<std::ptrdiff_t>(k);
  std::nth_element(v.begin(), at, v.end());
  return *at;
}

// A low-confidence region's height from its returns above the table near
// its centre: the weak returns of the glass surface itself lie on the
// object, the displaced returns lie below the table and the flying pixels
// of its outline mostly off its footprint. The 90th percentile of the
// heights (0.5 cm to 0.5 m) of the points within 6 cm across the table of
// their median position; absent with fewer than 5 such points.
void SurfaceHeight(const cloud::Points& points, const std::vector<uint32_t>& indices,
                   const Segmentation& seg, std::map<std::string, double>* a) {
  const Eigen::Vector3f u = seg.normal.unitOrthogonal(), v = seg.normal.cross(u);
  std::vector<Eigen::Vector2f> at;
  std::vector<float> heights, xs, ys;
  for (uint32_t i : indices) {
    const float h = seg.Height(points[i]);
    if (h < 0.005f || h > 0.5f) continue;
    at.emplace_back(u.dot(points[i]), v.dot(points[i]));
    heights.push_back(h);
    xs.push_back(at.back().x());
    ys.push_back(at.back().y());
  }
  if (at.size() < 5) return;
  const Eigen::Vector2f centre(KthSmallest(xs, xs.size() / 2), KthSmallest(ys, ys.size() / 2));
  std::vector<float> near;
  for (size_t k = 0; k < at.size(); ++k) {
    if ((at[k] - centre).norm() < 0.06f) near.push_back(heights[k]);
  }
  if (near.size() < 5) return;
  (*a)["surface_height"] = KthSmallest(near, near.size() * 90 / 100);
}

// The 5-95th percentile range.
float Spread(std::vector<float> v) {
  const auto rank = [&](double q) {
    return static_cast<size_t>(q * static_cast<double>(v.size() - 1));
  };
  return KthSmallest(v, rank(0.95)) - KthSmallest(v, rank(0.05));
}

// Width across the view of the points in the top quarter of the object's
// height (98th percentile) over that of the points between a quarter and
// 0.6 of it: a box or mug about 0.9, a bottle's neck over its body about 0.45.
void TopWidthRatio(const cloud::Points& points, const std::vector<uint32_t>& indices,
                   const Segmentation& seg, const Eigen::Vector3f& viewpoint,
                   std::map<std::string, double>* a) {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  std::vector<float> heights;
  for (uint32_t i : indices) {
    centre += points[i];
    heights.push_back(seg.Height(points[i]));
  }
  centre /= static_cast<float>(indices.size());
  Eigen::Vector3f view = centre - viewpoint;
  view -= seg.normal.dot(view) * seg.normal;
  if (!(view.norm() > 1e-6f)) return;
  const Eigen::Vector3f across = seg.normal.cross(view.normalized());
  std::vector<float> ranked = heights;
  const float top = KthSmallest(ranked, ranked.size() * 98 / 100);
  if (!(top > 0.03f)) return;
  std::vector<float> upper, lower;
  for (size_t k = 0; k < indices.size(); ++k) {
    const float x = across.dot(points[indices[k]]);
    if (heights[k] >= 0.75f * top)
      upper.push_back(x);
    else if (heights[k] >= 0.25f * top && heights[k] <= 0.6f * top)
      lower.push_back(x);
  }
  if (upper.size() < 5 || lower.size() < 5) return;
  const float base = Spread(std::move(lower));
  if (base > 1e-4f) (*a)["top_width_ratio"] = Spread(std::move(upper)) / base;
}

void Confidence(const std::vector<float>& confidence, float max_confidence,
                const std::vector<uint32_t>& indices, double low,
                std::map<std::string, double>* a) {
  size_t zero = 0, small = 0;
  for (uint32_t i : indices) {
    zero += confidence[i] == 0;
    small += confidence[i] < low * max_confidence;
  }
  (*a)["zero_confidence_share"] = static_cast<double>(zero) / indices.size();
  (*a)["low_confidence_share"] = static_cast<double>(small) / indices.size();
}

void Components(const cloud::Points& points, const ObjectCandidate& object, const Segmentation& seg,
                const Eigen::Vector3f& viewpoint, const FeatureOptions& o, ObjectFeatures* f) {
  for (const Component& c : object.components) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (uint32_t i : c.indices) mean += points[i].cast<double>();
    mean /= static_cast<double>(c.indices.size());
    ComponentFeatures cf;
    cf.role = c.role;
    cf.points = c.indices.size();
    cf.height = seg.Height(mean.cast<float>());
    cf.range = (mean.cast<float>() - viewpoint).norm();
    f->components.push_back(cf);
  }
  // Each other component against the main (largest) one: n - 1 relations
  // that say where the parts lie around the object's body. (All n^2 / 2
  // pairs would repeat the same evidence many times over for the objects
  // with many small near parts - plates, merged clusters - and drown the
  // other features.)
  const auto& cs = f->components;
  if (cs.size() < 2) return;
  const size_t main = static_cast<size_t>(
      std::max_element(cs.begin(), cs.end(),
                       [](const auto& x, const auto& y) { return x.points < y.points; }) -
      cs.begin());
  std::vector<size_t> others;
  for (size_t j = 0; j < cs.size(); ++j) {
    if (j != main) others.push_back(j);
  }
  std::stable_sort(others.begin(), others.end(),
                   [&](size_t x, size_t y) { return cs[x].points > cs[y].points; });
  if (o.max_relations > 0 && others.size() > static_cast<size_t>(o.max_relations))
    others.resize(static_cast<size_t>(o.max_relations));
  std::sort(others.begin(), others.end());
  for (size_t j : others) {
    const double dh = cs[main].height - cs[j].height;
    const double dr = cs[main].range - cs[j].range;
    ComponentRelation r;
    r.first = static_cast<int>(main);
    r.second = static_cast<int>(j);
    r.level = dh > o.same_level ? "above" : dh < -o.same_level ? "below" : "same";
    r.depth = dr > o.same_depth ? "behind" : dr < -o.same_depth ? "front" : "same";
    f->relations.push_back(r);
  }
}

// Pixel of a cloud point in a camera image; false when behind the camera.
bool Project(const CameraImage& cam, const Eigen::Isometry3d& cloud_to_camera,
             const Eigen::Vector3f& p, cv::Point2d* pixel) {
  const Eigen::Vector3d c = cloud_to_camera * p.cast<double>();
  if (!(c.z() > 1e-6)) return false;
  *pixel = {cam.fx * c.x() / c.z() + cam.cx, cam.fy * c.y() / c.z() + cam.cy};
  return true;
}

cv::Mat ObjectMask(const CameraImage& cam, const cloud::Points& points,
                   const std::vector<uint32_t>& indices, int dilate) {
  cv::Mat mask = cv::Mat::zeros(cam.image.size(), CV_8U);
  const Eigen::Isometry3d to_camera = cam.camera_in_cloud.inverse();
  for (uint32_t i : indices) {
    cv::Point2d px;
    if (!Project(cam, to_camera, points[i], &px)) continue;
    const int u = static_cast<int>(std::lround(px.x)), v = static_cast<int>(std::lround(px.y));
    if (u >= 0 && v >= 0 && u < mask.cols && v < mask.rows) mask.at<uint8_t>(v, u) = 255;
  }
  if (dilate > 0) {
    const cv::Mat kernel =
        cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * dilate + 1, 2 * dilate + 1));
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, kernel);
    cv::dilate(mask, mask, kernel);
  }
  return mask;
}

double EllipseResidual(const std::vector<cv::Point>& contour, const cv::RotatedRect& e) {
  const double a = e.size.width / 2, b = e.size.height / 2;
  const double c = std::cos(e.angle * kDegree), s = std::sin(e.angle * kDegree);
  double sum = 0;
  for (const auto& p : contour) {
    const double dx = p.x - e.center.x, dy = p.y - e.center.y;
    const double x = c * dx + s * dy, y = -s * dx + c * dy;
    sum += std::abs(x * x / (a * a) + y * y / (b * b) - 1);
  }
  return sum / contour.size();
}

// A circle lying parallel to the table, seen along the ray to the object,
// projects to an ellipse with b / a = |cos(angle(ray, normal))| and its
// minor axis along the image of the normal (checked when clearly elliptic).
bool OnTable(const Ellipse& e, const Eigen::Vector3d& ray, const Eigen::Vector3d& normal,
             const cv::Point2d& normal_dir, double max_error_deg) {
  const double expected =
      std::acos(std::min(1.0, std::abs(ray.normalized().dot(normal)))) / kDegree;
  if (std::abs(e.tilt_deg - expected) > max_error_deg) return false;
  if (e.b / e.a > 0.85 || cv::norm(normal_dir) < 1e-9) return true;
  const double minor = (e.angle_deg + 90) * kDegree;
  const double cosine = std::abs(std::cos(minor) * normal_dir.x + std::sin(minor) * normal_dir.y) /
                        cv::norm(normal_dir);
  return cosine >= std::cos(max_error_deg * kDegree);
}

// A contour cut at its corners (the direction over `step` pixels turns by
// more than max_turn_deg): the arcs of partly visible ellipses - the rim of
// a vessel whose far half runs into the silhouette, a base seen in front -
// each fitted on its own (section VI-B: partial ellipses are found too).
std::vector<std::vector<cv::Point>> Arcs(const std::vector<cv::Point>& contour, int step,
                                         double max_turn_deg) {
  const int n = static_cast<int>(contour.size());
  std::vector<std::vector<cv::Point>> arcs;
  if (n < 4 * step) return arcs;
  const auto direction = [&](int i) {
    const cv::Point d = contour[(i + step) % n] - contour[i];
    return std::atan2(static_cast<double>(d.y), static_cast<double>(d.x));
  };
  std::vector<char> corner(n, 0);
  for (int i = 0; i < n; ++i) {
    double turn = direction(i) - direction((i - step + n) % n);
    turn = std::abs(std::remainder(turn, 2 * M_PI)) / kDegree;
    corner[i] = turn > max_turn_deg;
  }
  int start = 0;
  while (start < n && !corner[start]) ++start;
  if (start == n) return arcs;  // No corner: the whole contour is tried as it is.
  std::vector<cv::Point> arc;
  for (int k = 1; k <= n; ++k) {
    const int i = (start + k) % n;
    if (corner[i]) {
      if (!arc.empty()) arcs.push_back(std::move(arc));
      arc.clear();
    } else {
      arc.push_back(contour[i]);
    }
  }
  if (!arc.empty()) arcs.push_back(std::move(arc));
  return arcs;
}

// Share of the ellipse's circumference (in its parameter angle, 10-degree
// bins) that the points cover.
double Coverage(const std::vector<cv::Point>& points, const cv::RotatedRect& e) {
  const double a = e.size.width / 2, b = e.size.height / 2;
  const double c = std::cos(e.angle * kDegree), s = std::sin(e.angle * kDegree);
  std::vector<char> bins(36, 0);
  for (const auto& p : points) {
    const double dx = p.x - e.center.x, dy = p.y - e.center.y;
    const double t = std::atan2((-s * dx + c * dy) / b, (c * dx + s * dy) / a);
    bins[std::min(35, static_cast<int>((t + M_PI) / (2 * M_PI) * 36))] = 1;
  }
  return std::count(bins.begin(), bins.end(), 1) / 36.0;
}

std::vector<Ellipse> FindEllipses(const CameraImage& cam, const cloud::Points& points,
                                  const ObjectCandidate& object, const Segmentation& seg,
                                  const FeatureOptions& o) {
  const cv::Mat mask = ObjectMask(cam, points, object.indices, o.dilate_pixels);
  const cv::Rect roi = cv::boundingRect(mask);
  std::vector<Ellipse> out;
  if (roi.area() == 0) return out;
  cv::Mat gray, edges;
  cv::cvtColor(cam.image(roi), gray, cv::COLOR_BGR2GRAY);
  cv::Canny(gray, edges, 40, 120);
  edges &= mask(roi);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(edges, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE, roi.tl());

  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (uint32_t i : object.indices) centroid += points[i].cast<double>();
  centroid /= static_cast<double>(object.indices.size());
  const Eigen::Isometry3d to_camera = cam.camera_in_cloud.inverse();
  const Eigen::Vector3d ray = to_camera * centroid;
  const Eigen::Vector3d normal = to_camera.linear() * seg.normal.cast<double>();
  cv::Point2d p0, p1;
  cv::Point2d normal_dir(0, 0);
  if (Project(cam, to_camera, centroid.cast<float>(), &p0) &&
      Project(cam, to_camera, (centroid + 0.05 * seg.normal.cast<double>()).cast<float>(), &p1)) {
    normal_dir = p1 - p0;
  }
  std::vector<std::vector<cv::Point>> pieces = contours;
  for (const auto& contour : contours) {
    for (auto& arc : Arcs(contour, 3, o.max_arc_turn_deg)) pieces.push_back(std::move(arc));
  }
  for (const auto& contour : pieces) {
    if (static_cast<int>(contour.size()) < o.min_ellipse_points) continue;
    const cv::RotatedRect r = cv::fitEllipse(contour);
    if (!(r.size.width > 0 && r.size.height > 0) || Coverage(contour, r) < o.min_arc_coverage)
      continue;
    Ellipse e;
    e.center_u = r.center.x;
    e.center_v = r.center.y;
    e.a = std::max(r.size.width, r.size.height) / 2;
    e.b = std::min(r.size.width, r.size.height) / 2;
    e.angle_deg = r.size.width >= r.size.height ? r.angle : r.angle + 90;
    const bool inside = std::isfinite(r.center.x) && std::isfinite(r.center.y) &&
                        cv::Rect(0, 0, mask.cols, mask.rows).contains(cv::Point(r.center));
    if (!inside || !(e.b >= o.min_ellipse_axis) || !mask.at<uint8_t>(cv::Point(r.center)) ||
        EllipseResidual(contour, r) > o.max_ellipse_residual) {
      continue;
    }
    e.ratio = e.a / cam.fx;
    e.tilt_deg = std::acos(std::min(1.0, e.b / e.a)) / kDegree;
    if (!OnTable(e, ray, normal, normal_dir, o.max_tilt_error_deg)) continue;
    const bool duplicate = std::any_of(out.begin(), out.end(), [&](const Ellipse& k) {
      return std::hypot(k.center_u - e.center_u, k.center_v - e.center_v) < 0.2 * e.a &&
             std::abs(k.a - e.a) < 0.2 * e.a;
    });
    if (!duplicate) out.push_back(e);
  }
  std::sort(out.begin(), out.end(), [](const Ellipse& x, const Ellipse& y) { return x.a > y.a; });
  if (static_cast<int>(out.size()) > o.max_ellipses) out.resize(o.max_ellipses);
  return out;
}

// Mean of a thermal image (bilinear-free: nearest pixel) over projected points.
double MeanTemperature(const CameraImage& cam, const cloud::Points& points,
                       const std::vector<uint32_t>& indices, size_t max_samples, bool* any) {
  const Eigen::Isometry3d to_camera = cam.camera_in_cloud.inverse();
  const size_t stride = std::max<size_t>(1, indices.size() / max_samples);
  double sum = 0;
  size_t n = 0;
  for (size_t k = 0; k < indices.size(); k += stride) {
    cv::Point2d px;
    if (!Project(cam, to_camera, points[indices[k]], &px)) continue;
    const int u = static_cast<int>(std::lround(px.x)), v = static_cast<int>(std::lround(px.y));
    if (u < 0 || v < 0 || u >= cam.image.cols || v >= cam.image.rows) continue;
    const float t = cam.image.at<float>(v, u);
    if (!std::isfinite(t)) continue;
    sum += t;
    ++n;
  }
  *any = n > 0;
  return n ? sum / n : 0;
}

double MeanField(const std::vector<float>& values, const std::vector<uint32_t>& indices,
                 bool* any) {
  double sum = 0;
  size_t n = 0;
  for (uint32_t i : indices) {
    if (!std::isfinite(values[i])) continue;
    sum += values[i];
    ++n;
  }
  *any = n > 0;
  return n ? sum / n : 0;
}

// Per-scene inputs shared by every object.
struct SceneData {
  cloud::Points points;
  std::optional<std::vector<float>> confidence, temperature;
  float max_confidence = 0;
  std::optional<CameraImage> color;
  const CameraImage* thermal = nullptr;
  double table_temperature = 0;
  bool table_temperature_known = false;
};

absl::StatusOr<SceneData> Prepare(const cloud::PointCloud& cloud, const Segmentation& seg,
                                  const SceneImages& images) {
  SceneData s;
  auto points = cloud::ReadPoints(cloud);
  if (!points.ok()) return points.status();
  s.points = *std::move(points);
  if (cloud.HasField("confidence")) {
    auto c = cloud::ReadFloatField(cloud, "confidence");
    if (!c.ok()) return c.status();
    for (float v : *c) {
      if (std::isfinite(v)) s.max_confidence = std::max(s.max_confidence, v);
    }
    s.confidence = *std::move(c);
  }
  if (images.color) {
    if (auto st = images.color->Validate(false); !st.ok()) return st;
    s.color = images.color;
  } else {
    s.color = OrganizedColorImage(cloud, s.points);
  }
  if (images.thermal) {
    if (auto st = images.thermal->Validate(true); !st.ok()) return st;
    s.thermal = &*images.thermal;
    s.table_temperature =
        MeanTemperature(*s.thermal, s.points, seg.table_indices, 5000, &s.table_temperature_known);
  } else if (cloud.HasField("temperature")) {
    auto t = cloud::ReadFloatField(cloud, "temperature");
    if (!t.ok()) return t.status();
    s.temperature = *std::move(t);
    s.table_temperature = MeanField(*s.temperature, seg.table_indices, &s.table_temperature_known);
  }
  return s;
}

ObjectFeatures Describe(const SceneData& s, const cloud::PointCloud& cloud, const Segmentation& seg,
                        const ObjectCandidate& object, const FeatureOptions& o) {
  ObjectFeatures f;
  auto& a = f.attributes;
  const SurfaceNormals normals = EstimateNormals(s.points, object.indices, o.normal_neighbours);
  a["normal_angle"] = NormalAngle(normals, seg.normal);
  Heights(s.points, object, seg, &a);
  f.labels["appearance"] = object.low_confidence_region ? "low_confidence" : "opaque";
  Footprint(s.points, object.indices, seg, o.octree_leaf, &a);
  Shape(s.points, object.indices, &a);
  if (object.low_confidence_region) {
    SurfaceHeight(s.points, object.indices, seg, &a);
  } else {
    FacetShare(normals, seg, &a);
    TopWidthRatio(s.points, object.indices, seg, cloud.sensor_origin.translation().cast<float>(),
                  &a);
  }
  if (s.confidence)
    Confidence(*s.confidence, s.max_confidence, object.indices, o.low_confidence, &a);
  Components(s.points, object, seg, cloud.sensor_origin.translation().cast<float>(), o, &f);
  if (s.color) {
    f.ellipses = FindEllipses(*s.color, s.points, object, seg, o);
    a["ellipses"] = static_cast<double>(f.ellipses.size());
  }
  if (s.table_temperature_known) {
    bool any = false;
    const double t = s.thermal ? MeanTemperature(*s.thermal, s.points, object.indices, 5000, &any)
                               : MeanField(*s.temperature, object.indices, &any);
    if (any) a["temperature_difference"] = t - s.table_temperature;
  }
  return f;
}

}  // namespace

absl::Status CameraImage::Validate(bool thermal) const {
  const char* what = thermal ? "thermal image" : "colour image";
  if (image.empty()) return absl::InvalidArgumentError(absl::StrCat(what, ": empty"));
  if (image.type() != (thermal ? CV_32FC1 : CV_8UC3)) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, thermal ? ": needs 32FC1 temperatures" : ": needs 8-bit BGR"));
  }
  if (!(fx > 0 && fy > 0))
    return absl::InvalidArgumentError(absl::StrCat(what, ": fx, fy must be > 0"));
  return absl::OkStatus();
}

absl::Status FeatureOptions::Validate() const {
  if (!(octree_leaf > 0)) return absl::InvalidArgumentError("octree_leaf: must be > 0");
  if (normal_neighbours < 3) return absl::InvalidArgumentError("normal_neighbours: must be >= 3");
  if (!(same_level >= 0 && same_depth >= 0))
    return absl::InvalidArgumentError("same_level, same_depth: must be >= 0");
  if (dilate_pixels < 0) return absl::InvalidArgumentError("dilate_pixels: must be >= 0");
  if (min_ellipse_points < 5) return absl::InvalidArgumentError("min_ellipse_points: must be >= 5");
  if (max_ellipses < 0) return absl::InvalidArgumentError("max_ellipses: must be >= 0");
  if (max_relations < 0) return absl::InvalidArgumentError("max_relations: must be >= 0");
  if (!(max_arc_turn_deg > 0) || !(min_arc_coverage >= 0 && min_arc_coverage <= 1))
    return absl::InvalidArgumentError(
        "max_arc_turn_deg: must be > 0; min_arc_coverage: must be in [0, 1]");
  return absl::OkStatus();
}

std::optional<CameraImage> OrganizedColorImage(const cloud::PointCloud& cloud,
                                               const cloud::Points& points) {
  const cloud::Field* rgb = cloud.FindField("rgb");
  if (rgb == nullptr) rgb = cloud.FindField("rgba");
  if (!cloud.organized() || rgb == nullptr || cloud::SizeOf(rgb->datatype) != 4)
    return std::nullopt;
  // Camera frame: the sensor's. Fit u = fx x/z + cx and v = fy y/z + cy.
  const Eigen::Isometry3d to_sensor = cloud.sensor_origin.inverse();
  Eigen::Matrix2d au = Eigen::Matrix2d::Zero(), av = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
  size_t n = 0;
  const size_t stride = std::max<size_t>(1, points.size() / 20000);
  for (size_t i = 0; i < points.size(); i += stride) {
    if (!points[i].allFinite()) continue;
    const Eigen::Vector3d c = to_sensor * points[i].cast<double>();
    if (!(c.z() > 1e-3)) continue;
    const double u = static_cast<double>(i % cloud.width), v = static_cast<double>(i / cloud.width);
    const Eigen::Vector2d xu(c.x() / c.z(), 1), xv(c.y() / c.z(), 1);
    au += xu * xu.transpose();
    bu += xu * u;
    av += xv * xv.transpose();
    bv += xv * v;
    ++n;
  }
  if (n < 100) return std::nullopt;
  const Eigen::Vector2d pu = au.ldlt().solve(bu), pv = av.ldlt().solve(bv);
  CameraImage cam;
  cam.fx = pu[0];
  cam.cx = pu[1];
  cam.fy = pv[0];
  cam.cy = pv[1];
  if (!(cam.fx > 0 && cam.fy > 0)) return std::nullopt;
  cam.camera_in_cloud = cloud.sensor_origin;
  cam.image = cv::Mat(static_cast<int>(cloud.height), static_cast<int>(cloud.width), CV_8UC3);
  for (size_t i = 0; i < cloud.size(); ++i) {
    uint32_t packed;
    std::memcpy(&packed, cloud.PointData(i) + rgb->offset, 4);
    cam.image.at<cv::Vec3b>(static_cast<int>(i / cloud.width), static_cast<int>(i % cloud.width)) =
        cv::Vec3b(packed & 0xff, (packed >> 8) & 0xff, (packed >> 16) & 0xff);
  }
  return cam;
}

absl::StatusOr<std::vector<ObjectFeatures>> ComputeFeatures(const cloud::PointCloud& cloud,
                                                            const Segmentation& seg,
                                                            const SceneImages& images,
                                                            const FeatureOptions& options) {
  if (auto st = options.Validate(); !st.ok()) return st;
  auto scene = Prepare(cloud, seg, images);
  if (!scene.ok()) return scene.status();
  std::vector<ObjectFeatures> out;
  for (const ObjectCandidate& object : seg.objects) {
    out.push_back(Describe(*scene, cloud, seg, object, options));
  }
  return out;
}

}  // namespace percept::tabletop
