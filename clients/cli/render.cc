#include "clients/cli/render.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace percept::render {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
const cv::Vec3b kBackground(34, 30, 28);
const cv::Vec3b kUnlabeled(150, 150, 150);

cv::Vec3b Rgb(int r, int g, int b) { return cv::Vec3b(b, g, r); }

// Percentile q in [0, 1] of `values` (reordered).
float Percentile(std::vector<float>& values, double q) {
  const size_t k = static_cast<size_t>(q * (values.size() - 1));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

struct Range {
  float lo, hi;
  float span() const { return std::max(hi - lo, 1e-6f); }
};

Range RobustRange(std::vector<float> values, double tail) {
  return {Percentile(values, tail), Percentile(values, 1 - tail)};
}

// A pinhole camera looking at `target` from direction `forward`.
struct Camera {
  Eigen::Vector3f position, right, up, forward;

  // Image-plane coordinates (x right, y up) and depth; depth <= 0 is behind.
  Eigen::Vector3f Project(const Eigen::Vector3f& p) const {
    const Eigen::Vector3f q = p - position;
    const float depth = q.dot(forward);
    return {q.dot(right) / depth, q.dot(up) / depth, depth};
  }
};

// Angle of the long horizontal axis of the points (PCA of x, y).
float LongAxisAngle(const cloud::Points& points, const std::vector<uint32_t>& indices) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (uint32_t i : indices) mean += points[i].head<2>().cast<double>();
  mean /= indices.size();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (uint32_t i : indices) {
    const Eigen::Vector2d d = points[i].head<2>().cast<double>() - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(cov);
  const Eigen::Vector2d axis = solver.eigenvectors().col(1);
  return static_cast<float>(std::atan2(axis.y(), axis.x()));
}

Camera OrbitCamera(const Eigen::Vector3f& target, float radius, float yaw, const Options& o) {
  const float pitch = static_cast<float>(o.elevation_deg * std::numbers::pi / 180);
  const float fov = static_cast<float>(o.field_of_view_deg * std::numbers::pi / 180);
  Camera c;
  c.forward = Eigen::Vector3f(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw),
                              -std::sin(pitch));
  c.right = c.forward.cross(Eigen::Vector3f::UnitZ()).normalized();
  c.up = c.right.cross(c.forward);
  c.position = target - c.forward * (radius / std::sin(fov / 2));
  return c;
}

// Where projected points land in the image, and how large they are drawn.
struct Viewport {
  int width, height;
  float scale, center_x, center_y;  // Image-plane units -> pixels.
  Range depth;

  cv::Point Pixel(const Eigen::Vector3f& projected) const {
    return {static_cast<int>(std::lround(width / 2.0f + (projected.x() - center_x) * scale)),
            static_cast<int>(std::lround(height / 2.0f - (projected.y() - center_y) * scale))};
  }
};

Viewport FitViewport(const std::vector<Eigen::Vector3f>& projected, const Options& o) {
  std::vector<float> xs, ys, zs;
  for (const auto& p : projected) {
    if (p.z() <= 0) continue;
    xs.push_back(p.x());
    ys.push_back(p.y());
    zs.push_back(p.z());
  }
  const Range x = RobustRange(xs, 0.005), y = RobustRange(ys, 0.005);
  Viewport v;
  v.width = o.width;
  const double aspect = std::clamp<double>(y.span() / x.span(), o.min_aspect, o.max_aspect);
  v.height = static_cast<int>(o.width * aspect);
  const float margin = 0.04f * o.width;
  v.scale = std::min((v.width - 2 * margin) / x.span(), (v.height - 2 * margin) / y.span());
  v.center_x = (x.lo + x.hi) / 2;
  v.center_y = (y.lo + y.hi) / 2;
  v.depth = RobustRange(zs, 0.01);
  return v;
}

// Nearest depth per pixel and the point it came from (-1: background).
struct DepthImage {
  cv::Mat1f depth;
  cv::Mat1i index;
};

DepthImage Splat(const std::vector<Eigen::Vector3f>& projected, const Viewport& v,
                 const Options& o) {
  DepthImage image{cv::Mat1f(v.height, v.width, kInf), cv::Mat1i(v.height, v.width, -1)};
  for (size_t i = 0; i < projected.size(); ++i) {
    const Eigen::Vector3f& p = projected[i];
    if (!(p.z() > 0)) continue;
    const float t = std::clamp((p.z() - v.depth.lo) / v.depth.span(), 0.0f, 1.0f);
    const int size =
        static_cast<int>(std::lround(o.near_point_px + t * (o.far_point_px - o.near_point_px)));
    const cv::Point c = v.Pixel(p);
    const int x0 = c.x - size / 2, y0 = c.y - size / 2;
    for (int y = std::max(y0, 0); y < std::min(y0 + size, v.height); ++y) {
      for (int x = std::max(x0, 0); x < std::min(x0 + size, v.width); ++x) {
        if (p.z() < image.depth(y, x)) {
          image.depth(y, x) = p.z();
          image.index(y, x) = static_cast<int>(i);
        }
      }
    }
  }
  return image;
}

// Eye-dome lighting: darkening from the log-depth steps to the pixels two
// pixels away in 8 directions; background neighbours count as no step.
float EyeDome(const DepthImage& image, int x, int y, float strength) {
  static const int kDx[] = {2, 2, 0, -2, -2, -2, 0, 2}, kDy[] = {0, 2, 2, 2, 0, -2, -2, -2};
  const float z = std::log(image.depth(y, x));
  float sum = 0;
  for (int k = 0; k < 8; ++k) {
    const int nx = x + kDx[k], ny = y + kDy[k];
    if (nx < 0 || ny < 0 || nx >= image.depth.cols || ny >= image.depth.rows) continue;
    const float n = image.depth(ny, nx);
    if (n < kInf) sum += std::max(0.0f, z - std::log(n));
  }
  return std::exp(-strength * 100 * sum / 8);
}

cv::Mat Shade(const DepthImage& image, const std::vector<cv::Vec3b>& colors, const Viewport& v,
              const Options& o) {
  cv::Mat3b out(image.depth.size(), kBackground);
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) {
      const int i = image.index(y, x);
      if (i < 0) continue;
      const float t = std::clamp((image.depth(y, x) - v.depth.lo) / v.depth.span(), 0.0f, 1.0f);
      const float light =
          (1.0f - 0.2f * t) * EyeDome(image, x, y, static_cast<float>(o.edl_strength));
      const cv::Vec3b& c = colors[i];
      out(y, x) =
          cv::Vec3b(cv::saturate_cast<uchar>(c[0] * light), cv::saturate_cast<uchar>(c[1] * light),
                    cv::saturate_cast<uchar>(c[2] * light));
    }
  }
  return out;
}

// Picks the side of the long axis to look from: the one where fewer points
// hide behind others (the scanned faces of facades point at the sensor).
float ChooseYaw(const cloud::Points& points, const std::vector<uint32_t>& finite,
                const Eigen::Vector3f& target, float radius, const Options& o) {
  const float side = LongAxisAngle(points, finite) + static_cast<float>(std::numbers::pi / 2) +
                     static_cast<float>(o.azimuth_deg * std::numbers::pi / 180);
  Options coarse = o;
  coarse.width = std::min(o.width, 400);
  coarse.near_point_px = coarse.far_point_px = 1;
  float best_yaw = side;
  size_t best_visible = 0;
  for (float yaw : {side, side + static_cast<float>(std::numbers::pi)}) {
    const Camera camera = OrbitCamera(target, radius, yaw, coarse);
    std::vector<Eigen::Vector3f> projected;
    for (uint32_t i : finite) projected.push_back(camera.Project(points[i]));
    const DepthImage image = Splat(projected, FitViewport(projected, coarse), coarse);
    std::vector<int> ids(image.index.begin(), image.index.end());
    std::sort(ids.begin(), ids.end());
    const size_t visible = std::unique(ids.begin(), ids.end()) - ids.begin();
    if (visible > best_visible) best_visible = visible, best_yaw = yaw;
  }
  return best_yaw;
}

// 256 colours of the turbo colour map, low to high.
cv::Mat3b TurboLut() {
  cv::Mat1b ramp(1, 256);
  for (int k = 0; k < 256; ++k) ramp(0, k) = static_cast<uchar>(k);
  cv::Mat3b lut;
  cv::applyColorMap(ramp, lut, cv::COLORMAP_TURBO);
  return lut;
}

std::vector<cv::Vec3b> HeightColors(const cloud::Points& points,
                                    const std::vector<uint32_t>& finite, Range z) {
  const cv::Mat3b lut = TurboLut();
  std::vector<cv::Vec3b> colors;
  for (uint32_t i : finite) {
    const float t = std::clamp((points[i].z() - z.lo) / z.span(), 0.0f, 1.0f);
    colors.push_back(lut(0, static_cast<int>(t * 255)));
  }
  return colors;
}

// One colour per class; a class whose semantic colour an earlier class took
// gets the next unused palette colour instead.
std::vector<cv::Vec3b> ClassTable(const std::vector<std::string>& names) {
  std::vector<cv::Vec3b> table;
  int next_palette = 0;
  for (size_t k = 0; k < names.size(); ++k) {
    cv::Vec3b c = ClassColor(static_cast<int>(k), names[k]);
    while (std::find(table.begin(), table.end(), c) != table.end()) {
      c = ClassColor(next_palette++, "");
    }
    table.push_back(c);
  }
  return table;
}

using LegendRows = std::vector<std::pair<cv::Vec3b, std::string>>;

// The corner of `size` (top left, top right, bottom left, bottom right) that
// covers the fewest drawn points.
cv::Rect EmptiestCorner(const cv::Mat1i& index, cv::Size size, int pad) {
  const int w = std::min(size.width, index.cols - 2 * pad),
            h = std::min(size.height, index.rows - 2 * pad);
  cv::Rect best;
  int best_count = std::numeric_limits<int>::max();
  for (int x : {pad, index.cols - pad - w}) {
    for (int y : {pad, index.rows - pad - h}) {
      const cv::Rect box(x, y, w, h);
      const int count = cv::countNonZero(index(box) >= 0);
      if (count < best_count) best_count = count, best = box;
    }
  }
  return best;
}

// A translucent dark box holding `rows` of swatch + text, in the corner
// with the fewest points.
void DrawLegend(cv::Mat& image, const cv::Mat1i& index, const LegendRows& rows) {
  const double scale = std::max(0.45, image.cols / 2400.0);
  const int line = static_cast<int>(30 * scale / 0.66), pad = line / 2, swatch = line * 6 / 10;
  int text_width = 0;
  for (const auto& [color, text] : rows) {
    int baseline = 0;
    text_width = std::max(
        text_width, cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline).width);
  }
  const cv::Rect box = EmptiestCorner(
      index, {3 * pad + swatch + text_width, 2 * pad + line * static_cast<int>(rows.size())}, pad);
  cv::Mat roi = image(box);
  cv::Mat dark(roi.size(), roi.type(), cv::Scalar(16, 16, 16));
  cv::addWeighted(roi, 0.3, dark, 0.7, 0, roi);
  for (size_t r = 0; r < rows.size(); ++r) {
    const int y = box.y + pad + static_cast<int>(r) * line;
    cv::rectangle(image, cv::Rect(box.x + pad, y + (line - swatch) / 2, swatch, swatch),
                  cv::Scalar(rows[r].first), cv::FILLED);
    cv::putText(image, rows[r].second, cv::Point(box.x + 2 * pad + swatch, y + line * 7 / 10),
                cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(235, 235, 235), 1, cv::LINE_AA);
  }
}

// Class name and share of the points, per class.
LegendRows ClassLegend(const Classes& classes, const std::vector<cv::Vec3b>& table) {
  std::vector<int64_t> counts(classes.names.size() + 1, 0);
  for (int32_t l : classes.labels) {
    ++counts[l >= 0 && l < static_cast<int32_t>(classes.names.size()) ? l : classes.names.size()];
  }
  const double total = std::max<double>(1, classes.labels.size());
  LegendRows rows;
  for (size_t k = 0; k < classes.names.size(); ++k) {
    rows.push_back(
        {table[k], absl::StrFormat("%s  %.1f%%", classes.names[k], 100 * counts[k] / total)});
  }
  if (counts.back() > 0) {
    rows.push_back({kUnlabeled, absl::StrFormat("unlabeled  %.1f%%", 100 * counts.back() / total)});
  }
  return rows;
}

LegendRows HeightLegend(Range z) {
  const cv::Mat3b lut = TurboLut();
  LegendRows rows;
  for (int step = 4; step >= 0; --step) {
    const float t = step / 4.0f;
    rows.push_back(
        {lut(0, static_cast<int>(t * 255)), absl::StrFormat("z %.1f m", z.lo + t * z.span())});
  }
  return rows;
}

}  // namespace

absl::Status Options::Validate() const {
  if (width < 64 || width > 16384)
    return absl::InvalidArgumentError("width: must be in [64, 16384]");
  if (!(min_aspect > 0 && min_aspect <= max_aspect && max_aspect <= 4)) {
    return absl::InvalidArgumentError("min_aspect, max_aspect: need 0 < min <= max <= 4");
  }
  if (!(elevation_deg > 0 && elevation_deg <= 90)) {
    return absl::InvalidArgumentError("elevation_deg: must be in (0, 90]");
  }
  if (!(field_of_view_deg > 1 && field_of_view_deg < 150)) {
    return absl::InvalidArgumentError("field_of_view_deg: must be in (1, 150)");
  }
  if (near_point_px < 1 || far_point_px < 1 || near_point_px > 16 || far_point_px > 16) {
    return absl::InvalidArgumentError("near_point_px, far_point_px: must be in [1, 16]");
  }
  if (!(edl_strength >= 0)) return absl::InvalidArgumentError("edl_strength: must be >= 0");
  return absl::OkStatus();
}

cv::Vec3b ClassColor(int k, const std::string& name) {
  static const std::vector<std::pair<std::vector<std::string>, cv::Vec3b>> kSemantic = {
      {{"ground", "road", "floor", "terrain", "walkway", "grass"}, Rgb(176, 164, 140)},
      {{"vegetation", "tree", "bush", "foliage", "plant"}, Rgb(70, 185, 70)},
      {{"facade", "building", "wall"}, Rgb(110, 160, 240)},
      {{"pole", "trunk", "post"}, Rgb(235, 60, 50)},
      {{"wire", "cable"}, Rgb(255, 215, 0)},
      {{"vehicle", "car"}, Rgb(225, 90, 210)},
      {{"table"}, Rgb(200, 150, 95)},
  };
  static const std::vector<cv::Vec3b> kPalette = {
      Rgb(255, 150, 30),  Rgb(90, 180, 240), Rgb(60, 190, 90),  Rgb(230, 60, 60),
      Rgb(170, 110, 230), Rgb(240, 220, 60), Rgb(40, 210, 200), Rgb(240, 120, 190),
      Rgb(170, 120, 70),  Rgb(170, 220, 60), Rgb(90, 110, 230), Rgb(220, 220, 220)};
  const std::string lower = absl::AsciiStrToLower(name);
  for (const auto& [words, color] : kSemantic) {
    for (const std::string& w : words) {
      if (absl::StrContains(lower, w)) return color;
    }
  }
  return kPalette[static_cast<size_t>(std::max(k, 0)) % kPalette.size()];
}

absl::StatusOr<cv::Mat> Render(const cloud::Points& points, const Classes* classes,
                               const Options& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (classes && classes->labels.size() != points.size()) {
    return absl::InvalidArgumentError(absl::StrCat("classes: ", classes->labels.size(),
                                                   " labels for ", points.size(), " points"));
  }
  const std::vector<uint32_t> finite = cloud::FiniteIndices(points);
  if (finite.empty()) return absl::InvalidArgumentError("points: no finite point to render");

  std::vector<float> axis[3];
  for (uint32_t i : finite) {
    for (int a = 0; a < 3; ++a) axis[a].push_back(points[i][a]);
  }
  const Range x = RobustRange(axis[0], 0.005), y = RobustRange(axis[1], 0.005),
              z = RobustRange(axis[2], 0.005);
  const Eigen::Vector3f target((x.lo + x.hi) / 2, (y.lo + y.hi) / 2, (z.lo + z.hi) / 2);
  const float radius = std::max(0.5f * Eigen::Vector3f(x.span(), y.span(), z.span()).norm(), 1e-3f);

  const float yaw = ChooseYaw(points, finite, target, radius, options);
  const Camera camera = OrbitCamera(target, radius, yaw, options);
  std::vector<Eigen::Vector3f> projected;
  projected.reserve(finite.size());
  for (uint32_t i : finite) projected.push_back(camera.Project(points[i]));
  const Viewport viewport = FitViewport(projected, options);

  std::vector<cv::Vec3b> colors;
  std::vector<cv::Vec3b> table;
  if (classes) {
    table = ClassTable(classes->names);
    for (uint32_t i : finite) {
      const int32_t l = classes->labels[i];
      colors.push_back(l >= 0 && l < static_cast<int32_t>(table.size()) ? table[l] : kUnlabeled);
    }
  } else {
    colors = HeightColors(points, finite, RobustRange(axis[2], 0.01));
  }
  const DepthImage depth = Splat(projected, viewport, options);
  cv::Mat image = Shade(depth, colors, viewport, options);
  if (options.legend) {
    DrawLegend(image, depth.index,
               classes ? ClassLegend(*classes, table) : HeightLegend(RobustRange(axis[2], 0.01)));
  }
  return image;
}

absl::Status WritePng(const cv::Mat& image, const std::string& path) {
  try {
    if (cv::imwrite(path, image)) return absl::OkStatus();
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("cannot write ", path, ": ", e.what()));
  }
  return absl::InternalError(absl::StrCat("cannot write ", path));
}

}  // namespace percept::render
