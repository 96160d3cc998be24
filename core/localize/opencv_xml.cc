#include "core/localize/opencv_xml.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/core/persistence.hpp>

#include "absl/strings/str_cat.h"

namespace percept::localize {
namespace {

constexpr float kThresholdEps = 1e-5f;  // cv::CascadeClassifier's THRESHOLD_EPS.

absl::Status Bad(const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat("opencv cascade: ", what));
}

absl::StatusOr<HaarFeature> ReadFeature(const cv::FileNode& node, const std::string& where) {
  const cv::FileNode rects = node["rects"];
  if (!rects.isSeq() || rects.size() < 2 || rects.size() > 3)
    return Bad(absl::StrCat(where, ": 'rects' must list 2 or 3 rectangles"));
  HaarFeature f;
  int k = 0;
  for (const cv::FileNode& r : rects) {
    if (!r.isSeq() || r.size() != 5)
      return Bad(absl::StrCat(where, ": a rect must be 'x y w h weight'"));
    f.rects[k] = {static_cast<int>(r[0]), static_cast<int>(r[1]), static_cast<int>(r[2]),
                  static_cast<int>(r[3]), static_cast<float>(static_cast<double>(r[4]))};
    ++k;
  }
  f.tilted = !node["tilted"].empty() && static_cast<int>(node["tilted"]) != 0;
  return f;
}

absl::StatusOr<Cascade> ReadNewFormat(const cv::FileNode& root) {
  Cascade c;
  if (static_cast<std::string>(root["featureType"]) != "HAAR")
    return Bad("featureType must be HAAR (LBP and HOG cascades are not supported)");
  c.width = static_cast<int>(root["width"]);
  c.height = static_cast<int>(root["height"]);
  const cv::FileNode params = root["featureParams"];
  if (!params.empty() && static_cast<int>(params["maxCatCount"]) != 0)
    return Bad("categorical features (maxCatCount > 0) are not supported");
  const cv::FileNode features = root["features"];
  if (!features.isSeq() || features.size() == 0) return Bad("missing 'features'");
  for (size_t i = 0; i < features.size(); ++i) {
    auto f = ReadFeature(features[static_cast<int>(i)], absl::StrCat("feature ", i));
    if (!f.ok()) return f.status();
    c.features.push_back(*f);
  }
  const cv::FileNode stages = root["stages"];
  if (!stages.isSeq() || stages.size() == 0) return Bad("missing 'stages'");
  for (size_t s = 0; s < stages.size(); ++s) {
    const cv::FileNode sn = stages[static_cast<int>(s)];
    Stage stage;
    if (sn["stageThreshold"].empty())
      return Bad(absl::StrCat("stage ", s, ": missing stageThreshold"));
    stage.threshold = static_cast<float>(static_cast<double>(sn["stageThreshold"])) - kThresholdEps;
    const cv::FileNode weak = sn["weakClassifiers"];
    if (!weak.isSeq() || weak.size() == 0)
      return Bad(absl::StrCat("stage ", s, ": missing weakClassifiers"));
    for (size_t w = 0; w < weak.size(); ++w) {
      const cv::FileNode nodes = weak[static_cast<int>(w)]["internalNodes"];
      const cv::FileNode leaves = weak[static_cast<int>(w)]["leafValues"];
      if (!nodes.isSeq() || nodes.size() == 0 || nodes.size() % 4 != 0 || !leaves.isSeq())
        return Bad(
            absl::StrCat("stage ", s, " tree ", w, ": internalNodes must be groups of 4 numbers"));
      Tree tree;
      for (size_t k = 0; k < nodes.size(); k += 4) {
        const int i = static_cast<int>(k);
        tree.nodes.push_back({static_cast<int>(nodes[i + 2]),
                              static_cast<float>(static_cast<double>(nodes[i + 3])),
                              static_cast<int>(nodes[i]), static_cast<int>(nodes[i + 1])});
      }
      for (const cv::FileNode& l : leaves)
        tree.leaves.push_back(static_cast<float>(static_cast<double>(l)));
      stage.trees.push_back(std::move(tree));
    }
    c.stages.push_back(std::move(stage));
  }
  return c;
}

absl::StatusOr<Cascade> ReadOldFormat(const cv::FileNode& root) {
  Cascade c;
  const cv::FileNode size = root["size"];
  if (!size.isSeq() || size.size() != 2) return Bad("neither format: no stageType and no <size>");
  c.width = static_cast<int>(size[0]);
  c.height = static_cast<int>(size[1]);
  const cv::FileNode stages = root["stages"];
  if (!stages.isSeq() || stages.size() == 0) return Bad("missing 'stages'");
  for (size_t s = 0; s < stages.size(); ++s) {
    const cv::FileNode sn = stages[static_cast<int>(s)];
    Stage stage;
    if (sn["stage_threshold"].empty())
      return Bad(absl::StrCat("stage ", s, ": missing stage_threshold"));
    stage.threshold =
        static_cast<float>(static_cast<double>(sn["stage_threshold"])) - kThresholdEps;
    const cv::FileNode trees = sn["trees"];
    if (!trees.isSeq() || trees.size() == 0)
      return Bad(absl::StrCat("stage ", s, ": missing trees"));
    for (size_t t = 0; t < trees.size(); ++t) {
      const cv::FileNode tn = trees[static_cast<int>(t)];
      const std::string where = absl::StrCat("stage ", s, " tree ", t);
      if (!tn.isSeq() || tn.size() == 0) return Bad(where + ": no nodes");
      Tree tree;
      for (size_t k = 0; k < tn.size(); ++k) {
        const cv::FileNode node = tn[static_cast<int>(k)];
        auto f = ReadFeature(node["feature"], absl::StrCat(where, " node ", k));
        if (!f.ok()) return f.status();
        if (node["threshold"].empty())
          return Bad(absl::StrCat(where, " node ", k, ": missing threshold"));
        TreeNode out;
        out.feature = static_cast<int>(c.features.size());
        c.features.push_back(*f);
        out.threshold = static_cast<float>(static_cast<double>(node["threshold"]));
        for (const char* side : {"left", "right"}) {
          int& child = side[0] == 'l' ? out.left : out.right;
          const cv::FileNode val = node[absl::StrCat(side, "_val")],
                             next = node[absl::StrCat(side, "_node")];
          if (!val.empty()) {
            child = -static_cast<int>(tree.leaves.size());
            tree.leaves.push_back(static_cast<float>(static_cast<double>(val)));
          } else if (!next.empty()) {
            child = static_cast<int>(next);
            if (child <= 0)
              return Bad(absl::StrCat(where, " node ", k, ": ", side, "_node must be > 0"));
          } else {
            return Bad(
                absl::StrCat(where, " node ", k, ": neither ", side, "_val nor ", side, "_node"));
          }
        }
        tree.nodes.push_back(out);
      }
      stage.trees.push_back(std::move(tree));
    }
    c.stages.push_back(std::move(stage));
  }
  return c;
}

}  // namespace

absl::StatusOr<std::string> OpenCvCascadeXml(const Cascade& c) {
  if (absl::Status s = c.Validate(); !s.ok()) return s;
  cv::FileStorage fs(".xml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  int max_weak = 0;
  for (const Stage& s : c.stages) max_weak = std::max<int>(max_weak, s.trees.size());
  int max_depth = 1;
  for (const Stage& s : c.stages)
    for (const Tree& t : s.trees) max_depth = std::max<int>(max_depth, t.nodes.size());
  fs << "cascade"
     << "{";
  fs << "stageType"
     << "BOOST"
     << "featureType"
     << "HAAR"
     << "height" << c.height << "width" << c.width;
  fs << "stageParams"
     << "{"
     << "boostType"
     << "GAB"
     << "minHitRate" << 0.995 << "maxFalseAlarm" << 0.5 << "weightTrimRate" << 0.95 << "maxDepth"
     << max_depth << "maxWeakCount" << max_weak << "}";
  fs << "featureParams"
     << "{"
     << "maxCatCount" << 0 << "featSize" << 1 << "mode" << (c.HasTilted() ? "ALL" : "BASIC") << "}";
  fs << "stageNum" << static_cast<int>(c.stages.size());
  fs << "stages"
     << "[";
  for (const Stage& s : c.stages) {
    fs << "{"
       << "maxWeakCount" << static_cast<int>(s.trees.size()) << "stageThreshold"
       << static_cast<double>(s.threshold + kThresholdEps) << "weakClassifiers"
       << "[";
    for (const Tree& t : s.trees) {
      fs << "{"
         << "internalNodes"
         << "[:";
      for (const TreeNode& n : t.nodes)
        fs << n.left << n.right << n.feature << static_cast<double>(n.threshold);
      fs << "]"
         << "leafValues"
         << "[:";
      for (float l : t.leaves) fs << static_cast<double>(l);
      fs << "]"
         << "}";
    }
    fs << "]"
       << "}";
  }
  fs << "]";
  fs << "features"
     << "[";
  for (const HaarFeature& f : c.features) {
    fs << "{"
       << "rects"
       << "[";
    for (const HaarRect& r : f.rects) {
      if (r.weight == 0) continue;
      fs << "[:" << r.x << r.y << r.w << r.h << static_cast<double>(r.weight) << "]";
    }
    fs << "]"
       << "tilted" << (f.tilted ? 1 : 0) << "}";
  }
  fs << "]"
     << "}";
  return fs.releaseAndGetString();
}

absl::Status WriteOpenCvCascade(const Cascade& cascade, const std::string& path) {
  auto xml = OpenCvCascadeXml(cascade);
  if (!xml.ok()) return xml.status();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << *xml;
  out.close();
  if (!out) return absl::InternalError(absl::StrCat("cannot write ", path));
  return absl::OkStatus();
}

absl::StatusOr<Cascade> ParseOpenCvCascade(const std::string& xml) {
  absl::StatusOr<Cascade> c = Bad("empty input");
  try {
    cv::FileStorage fs(xml, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) return Bad("not a readable XML/YAML cascade");
    const cv::FileNode root = fs.getFirstTopLevelNode();
    if (root.empty() || !root.isMap()) return Bad("the top-level node is not a map");
    c = root["stageType"].empty() ? ReadOldFormat(root) : ReadNewFormat(root);
  } catch (const cv::Exception& e) {
    return Bad(absl::StrCat("parse error: ", e.msg));
  }
  if (!c.ok()) return c.status();
  if (absl::Status s = c->Validate(); !s.ok()) return Bad(std::string(s.message()));
  return c;
}

absl::StatusOr<Cascade> ReadOpenCvCascade(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open cascade file ", path));
  std::stringstream text;
  text << in.rdbuf();
  auto c = ParseOpenCvCascade(text.str());
  if (!c.ok())
    return absl::Status(c.status().code(), absl::StrCat(path, ": ", c.status().message()));
  c->name = std::filesystem::path(path).stem().string();
  return c;
}

}  // namespace percept::localize
