// percept_rgbd_render: pictures of both rgbd methods on every real frame of
// $PERCEPT_SHARED_DATA/rgbd (NYU, SUN RGB-D, TUM, OpenCV's RGB-D odometry
// sample and three Kinect PCDs; no ground truth) and a montage of the 25
// mOSD scenes. Each picture: colour | geometric baseline | MRF, classes as
// colours over the image (wall blue, ground green, object red, unknown
// grey, no depth black). The MRF for the unlabeled frames is trained on 20
// simulated rooms (seeds 720001..); for mOSD, scenes at even positions are
// labeled by a model trained on the odd ones and vice versa.
//
//   percept_rgbd_render OUT_DIR
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/cloud/io.h"
#include "core/rgbd/datasets.h"
#include "core/rgbd/geometric.h"
#include "core/rgbd/mrf.h"
#include "tests/core/rgbd/rgbd_data.h"

namespace percept::rgbd {
namespace {

namespace fs = std::filesystem;

cv::Mat Overlay(const Frame& f, const std::vector<int32_t>& labels) {
  const cv::Vec3b colours[] = {{200, 90, 40}, {60, 180, 60}, {40, 40, 220}};  // BGR.
  cv::Mat out = f.color.clone();
  for (int v = 0; v < out.rows; ++v) {
    for (int u = 0; u < out.cols; ++u) {
      const size_t i = static_cast<size_t>(v) * out.cols + u;
      cv::Vec3b& p = out.at<cv::Vec3b>(v, u);
      const int32_t l = labels.empty() ? -2 : labels[i];
      if (l >= 0) {
        p = p / 2 + colours[l] / 2;
      } else if (l == -1 && std::isfinite(f.points.at<cv::Vec3f>(v, u)[2])) {
        p = cv::Vec3b(128, 128, 128) / 2 + p / 4;
      } else {
        p = cv::Vec3b(0, 0, 0);
      }
    }
  }
  return out;
}

cv::Mat Triplet(const Frame& f, const std::vector<int32_t>& baseline,
                const std::vector<int32_t>& mrf, double scale) {
  std::vector<cv::Mat> panels = {f.color, Overlay(f, baseline), Overlay(f, mrf)};
  for (auto& p : panels) cv::resize(p, p, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::Mat row;
  cv::hconcat(panels, row);
  return row;
}

std::vector<int32_t> Baseline(const Frame& f, const std::string& name) {
  GeometricOptions o;
  o.estimate_ground = true;
  o.up = {0, -1, 0};  // Camera frame, y down.
  auto r = SegmentGeometric(f, o);
  if (!r.ok()) {
    std::cerr << name << ": baseline: " << r.status() << "\n";
    return {};
  }
  return r->labels;
}

std::vector<int32_t> Mrf(const MrfModel& m, const Frame& f, const std::string& name) {
  auto r = LabelMrf(m, f);
  if (!r.ok()) {
    std::cerr << name << ": mrf: " << r.status() << "\n";
    return {};
  }
  return r->labels;
}

struct ImageFrame {
  std::string name, color, depth;
  Intrinsics k;
};

// Depth in metres from each dataset's encoding (data/README.md).
cv::Mat DepthMetres(const std::string& name, const cv::Mat& raw) {
  cv::Mat z(raw.size(), CV_32F, cv::Scalar(0));
  for (int v = 0; v < raw.rows; ++v) {
    for (int u = 0; u < raw.cols; ++u) {
      const uint16_t d = raw.at<uint16_t>(v, u);
      float m = 0;
      if (name == "NYU") {
        m = d < 1092 ? static_cast<float>(351.3 / (1092.5 - d)) : 0.f;
      } else if (name == "SUN") {
        m = static_cast<uint16_t>((d >> 3) | (d << 13)) * 0.001f;
      } else if (name == "TUM") {  // Metres x 5000.
        m = d / 5000.f;
      } else {  // The OpenCV sample: millimetres.
        m = d * 0.001f;
      }
      z.at<float>(v, u) = m > 0.3f && m < 10.f ? m : 0.f;
    }
  }
  return z;
}

int Run(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: " << argv[0] << " OUT_DIR\n";
    return 2;
  }
  const fs::path out = argv[1];
  fs::create_directories(out);
  const char* shared = std::getenv("PERCEPT_SHARED_DATA");
  if (!shared) {
    std::cerr << "set PERCEPT_SHARED_DATA\n";
    return 2;
  }
  const fs::path rgbd = fs::path(shared) / "rgbd";

  std::vector<LabeledFrame> sim;
  for (uint64_t seed = 720001; seed <= 720020; ++seed) sim.push_back(*SimRoomFrame(seed));
  auto sim_model = TrainMrf(sim, {});
  if (!sim_model.ok()) {
    std::cerr << sim_model.status() << "\n";
    return 1;
  }
  std::vector<std::pair<std::string, Frame>> frames;
  const std::vector<ImageFrame> images = {
      {"NYU", "NYU_color.ppm", "NYU_depth.pgm", {518.86, 519.47, 325.58, 253.74}},
      {"SUN", "SUN_color.jpg", "SUN_depth.png", {518.86, 519.47, 325.58, 253.74}},
      {"TUM", "TUM_color.png", "TUM_depth.png", {517.3, 516.5, 318.6, 255.3}},
      {"OpenCV",
       "opencv_rgbdodometry_image_00000.png",
       "opencv_rgbdodometry_depth_00000.png",
       {525, 525, 319.5, 239.5}}};
  for (const auto& i : images) {
    const cv::Mat color = cv::imread((rgbd / i.color).string(), cv::IMREAD_COLOR);
    const cv::Mat raw = cv::imread((rgbd / i.depth).string(), cv::IMREAD_ANYDEPTH);
    if (color.empty() || raw.type() != CV_16UC1) {
      std::cerr << i.name << ": cannot read\n";
      return 1;
    }
    cv::Mat z = DepthMetres(i.name, raw);
    if (i.name == "NYU") {  // 16-bit PGM byte order as read: keep the decoding that fits.
      cv::Mat swapped = raw.clone();
      for (auto it = swapped.begin<uint16_t>(); it != swapped.end<uint16_t>(); ++it) {
        *it = static_cast<uint16_t>((*it >> 8) | (*it << 8));
      }
      const cv::Mat zs = DepthMetres(i.name, swapped);
      if (cv::countNonZero(zs) > cv::countNonZero(z)) z = zs;
    }
    std::cerr << i.name << ": mean depth " << cv::mean(z, z > 0)[0] << " m over "
              << cv::countNonZero(z) << " pixels\n";
    auto f = FrameFromImages(color, z, i.k);
    if (!f.ok()) {
      std::cerr << i.name << ": " << f.status() << "\n";
      return 1;
    }
    frames.emplace_back(i.name, *std::move(f));
  }
  for (const char* pcd : {"office1", "five_people", "region_growing_rgb_tutorial"}) {
    auto c = cloud::ReadPcd((rgbd / (std::string(pcd) + ".pcd")).string());
    if (!c.ok()) return std::cerr << c.status() << "\n", 1;
    // Camera-frame Kinect clouds; their VIEWPOINT rotation is not a pose.
    c->sensor_origin = Eigen::Isometry3d::Identity();
    auto f = FrameFromCloud(*c);
    if (!f.ok()) {
      std::cerr << pcd << ": " << f.status() << "\n";
      continue;
    }
    frames.emplace_back(pcd, *std::move(f));
  }
  for (const auto& [name, f] : frames) {
    const std::string file = (out / ("rgbd_" + name + ".png")).string();
    cv::imwrite(file, Triplet(f, Baseline(f, name), Mrf(*sim_model, f, name), 0.5));
    std::cerr << "wrote " << file << "\n";
  }

  // mOSD: two-fold (even / odd positions), montage of 5 x 5 triplets.
  if (testing::HaveMosd()) {
    std::vector<LabeledFrame> mosd;
    for (int n : testing::MosdScenes()) mosd.push_back(*testing::Mosd(n));
    MrfOptions o;
    o.up = {0, -1, 0};
    std::vector<MrfModel> models;
    for (int half = 0; half < 2; ++half) {
      std::vector<LabeledFrame> train;
      for (size_t i = 0; i < mosd.size(); ++i) {
        if (static_cast<int>(i % 2) != half) train.push_back(mosd[i]);
      }
      models.push_back(*TrainMrf(train, o));
    }
    std::vector<cv::Mat> rows, row;
    for (size_t i = 0; i < mosd.size(); ++i) {
      const Frame& f = mosd[i].frame;
      row.push_back(
          Triplet(f, Baseline(f, mosd[i].source), Mrf(models[i % 2], f, mosd[i].source), 0.25));
      if (row.size() == 5) {
        cv::Mat r;
        cv::hconcat(row, r);
        rows.push_back(r);
        row.clear();
      }
    }
    cv::Mat montage;
    cv::vconcat(rows, montage);
    const std::string file = (out / "rgbd_mosd.png").string();
    cv::imwrite(file, montage);
    std::cerr << "wrote " << file << "\n";
  }
  return 0;
}

}  // namespace
}  // namespace percept::rgbd

int main(int argc, char** argv) { return percept::rgbd::Run(argc, argv); }
