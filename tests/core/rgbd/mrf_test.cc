#include "core/rgbd/mrf.h"

#include <algorithm>
#include <limits>

#include <gtest/gtest.h>

#include "core/eval/confusion.h"
#include "core/rgbd/geometric.h"
#include "core/rgbd/model_proto.h"
#include "core/rgbd/params.h"
#include "tests/core/rgbd/rgbd_data.h"
#include "tests/core/rgbd/synthetic.h"

namespace percept::rgbd {
namespace {

class MrfTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    for (uint64_t seed = 910001; seed <= 910006; ++seed) {
      auto f = testing::SimRoom(seed);
      ASSERT_TRUE(f.ok()) << f.status();
      train_->push_back(*std::move(f));
    }
    MrfOptions o;
    o.vocabulary.words = 60;
    auto m = TrainMrf(*train_, o);
    ASSERT_TRUE(m.ok()) << m.status();
    model_ = new MrfModel(*std::move(m));
  }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }
  static inline std::vector<LabeledFrame>* train_ = new std::vector<LabeledFrame>;
  static inline MrfModel* model_ = nullptr;
};

TEST_F(MrfTest, LabelsHeldOutRoomsWithNormalizedConfidences) {
  ASSERT_NE(model_, nullptr);
  EXPECT_TRUE(ValidateModel(*model_).ok());
  EXPECT_EQ(model_->appearance.words(), 60);
  EXPECT_EQ(model_->edge_bins, 6);
  auto f = testing::SimRoom(910101);
  ASSERT_TRUE(f.ok()) << f.status();
  auto r = LabelMrf(*model_, f->frame);
  ASSERT_TRUE(r.ok()) << r.status();
  const size_t n = f->truth.size();
  ASSERT_EQ(r->labels.size(), n);
  ASSERT_EQ(r->segments.size(), n);
  EXPECT_GT(r->regions, 1000);  // 640 x 480 / 15^2 = 1365 seeds.
  EXPECT_LE(r->lower_bound, r->energy + 1e-6);
  for (const auto& phi : r->region_confidence) {
    EXPECT_NEAR(phi[0] + phi[1] + phi[2], 1.0, 1e-9);
  }
  for (size_t i = 0; i < n; ++i) {
    ASSERT_GE(r->segments[i], 0);
    ASSERT_LT(r->segments[i], r->regions);
    const auto& phi = r->region_confidence[r->segments[i]];
    if (r->labels[i] >= 0) {
      EXPECT_FLOAT_EQ(r->confidence[i], phi[r->labels[i]]);
    }
  }
  eval::ConfusionMatrix m({kClassNames.begin(), kClassNames.end()});
  m.Add(f->truth, r->labels);
  EXPECT_GT(m.OverallAccuracy(), 0.7);
  EXPECT_GT(m.Scores(kWall).recall, 0.7);
  EXPECT_GT(m.Scores(kGround).recall, 0.7);

  // Everything below a confidence of 1 is unknown: only integral regions stay.
  MrfModel strict = *model_;
  strict.options.unknown_below = 1.0 - 1e-12;
  auto s = LabelMrf(strict, f->frame);
  ASSERT_TRUE(s.ok());
  for (size_t i = 0; i < n; i += 97) {
    const auto& phi = s->region_confidence[s->segments[i]];
    const double best = std::max({phi[0], phi[1], phi[2]});
    EXPECT_EQ(s->labels[i] < 0, best < 1.0 - 1e-12);
  }
}

TEST_F(MrfTest, NoRegularizationIsTheUnaryArgmin) {
  ASSERT_NE(model_, nullptr);
  auto f = testing::SimRoom(910102);
  ASSERT_TRUE(f.ok());
  MrfWeights w = model_->options.weights;
  w.normals = w.depth = 0;
  auto r = LabelMrf(*model_, f->frame, {}, &w);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->integral);  // Independent nodes: the LP is exact.
}

TEST_F(MrfTest, ObjectBiasTradesWallAndGroundForObject) {
  ASSERT_NE(model_, nullptr);
  auto f = testing::SimRoom(910102);
  ASSERT_TRUE(f.ok());
  auto count_objects = [&](double bias) {
    MrfModel m = *model_;
    m.options.object_bias = bias;
    auto r = LabelMrf(m, f->frame);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? std::count(r->labels.begin(), r->labels.end(), kObject) : 0;
  };
  const auto none = count_objects(0), some = count_objects(4), all = count_objects(1e6);
  EXPECT_LE(none, some);
  EXPECT_LT(some, all);
  EXPECT_EQ(all, static_cast<long>(f->truth.size()));  // Every region, holes filled.
  MrfOptions o;
  o.object_bias = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(o.Validate().code(), absl::StatusCode::kInvalidArgument);
}

// refine_from_baseline only turns wall or ground pixels the baseline calls
// object into object, and on a held-out room mostly where the truth is object.
TEST_F(MrfTest, BaselineRefinementOnlyAddsTheBaselinesObjectPixels) {
  MrfOptions o;
  o.vocabulary.words = 60;
  o.baseline_cue = true;
  auto cue = TrainMrf(*train_, o);
  ASSERT_TRUE(cue.ok()) << cue.status();
  auto f = testing::SimRoom(910103);
  ASSERT_TRUE(f.ok());
  auto plain = LabelMrf(*cue, f->frame);
  MrfModel refined_model = *cue;
  refined_model.options.refine_from_baseline = true;
  auto refined = LabelMrf(refined_model, f->frame);
  auto baseline = SegmentGeometric(f->frame, {});
  ASSERT_TRUE(plain.ok() && refined.ok() && baseline.ok());
  int changed = 0, changed_to_true_object = 0;
  for (size_t i = 0; i < f->truth.size(); ++i) {
    if (plain->labels[i] == refined->labels[i]) continue;
    ++changed;
    EXPECT_TRUE(plain->labels[i] == kWall || plain->labels[i] == kGround) << i;
    EXPECT_EQ(refined->labels[i], kObject) << i;
    EXPECT_EQ(baseline->labels[i], kObject) << i;
    changed_to_true_object += f->truth[i] == kObject;
  }
  EXPECT_GT(changed, 50);
  EXPECT_GT(changed_to_true_object, 0.8 * changed);
  eval::ConfusionMatrix before({kClassNames.begin(), kClassNames.end()}), after = before;
  before.Add(f->truth, plain->labels);
  after.Add(f->truth, refined->labels);
  EXPECT_GT(after.Scores(kObject).recall, before.Scores(kObject).recall);

  // With the cue, object_bias applies to the regions the baseline calls object only.
  MrfModel biased = *cue;
  biased.options.object_bias = 1e6;
  auto b = LabelMrf(biased, f->frame);
  ASSERT_TRUE(b.ok());
  const auto objects = [](const std::vector<int32_t>& l) {
    return std::count(l.begin(), l.end(), kObject);
  };
  EXPECT_GT(objects(b->labels), objects(plain->labels));
  EXPECT_LT(objects(b->labels), static_cast<long>(f->truth.size()) / 2);

  o.baseline_cue = false;
  o.refine_from_baseline = true;
  EXPECT_EQ(o.Validate().code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(MrfTest, ClearErrors) {
  ASSERT_NE(model_, nullptr);
  const Frame empty = testing::SyntheticFrame(
      64, 48, [](int, int) { return cv::Vec3b(1, 2, 3); },
      [](int, int) { return std::numeric_limits<float>::quiet_NaN(); });
  auto r = LabelMrf(*model_, empty);
  ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("no depth"), std::string::npos) << r.status();
  // Truth of the wrong size names the frame.
  std::vector<LabeledFrame> bad = {(*train_)[0]};
  bad[0].truth.pop_back();
  auto t = TrainMrf(bad, {});
  ASSERT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(t.status().message().find(bad[0].source), std::string::npos) << t.status();
  // A model whose tables do not fit its options.
  MrfModel broken = *model_;
  broken.options.angle_bins = 4;
  EXPECT_EQ(LabelMrf(broken, (*train_)[0].frame).status().code(),
            absl::StatusCode::kInvalidArgument);
  MrfOptions o;
  o.weights.depth = -1;
  EXPECT_EQ(TrainMrf(*train_, o).status().code(), absl::StatusCode::kInvalidArgument);
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_EQ(LabelMrf(*model_, (*train_)[0].frame, cancel).status().code(),
            absl::StatusCode::kCancelled);
}

TEST_F(MrfTest, ProtoRoundTripLabelsIdentically) {
  ASSERT_NE(model_, nullptr);
  v1::RgbdMrfParams message;
  MrfToProto(*model_, &message);
  v1::RgbdMrfParams parsed;
  ASSERT_TRUE(parsed.ParseFromString(message.SerializeAsString()));
  auto back = MrfFromProto(parsed);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(MrfOptionsMap(back->options), MrfOptionsMap(model_->options));
  const Frame& f = (*train_)[1].frame;
  auto a = LabelMrf(*model_, f), b = LabelMrf(*back, f);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->labels, b->labels);
  v1::RgbdMrfParams bad = parsed;
  bad.mutable_appearance()->mutable_codebook()->RemoveLast();
  EXPECT_EQ(MrfFromProto(bad).status().code(), absl::StatusCode::kInvalidArgument);
  bad = parsed;
  (*bad.mutable_options())["angle_bins"] = "7";
  EXPECT_EQ(MrfFromProto(bad).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(MrfParams, KeysRoundTripAndUnknownKeysAreNamed) {
  MrfOptions o;
  ASSERT_TRUE(SetMrfOptions({{"regularization", "1"}, {"words", "50"}, {"up_y", "-1"}}, &o).ok());
  EXPECT_EQ(o.weights.normals, 1.0);
  EXPECT_EQ(o.weights.depth, 1.0);
  EXPECT_EQ(o.vocabulary.words, 50);
  EXPECT_EQ(o.up.y(), -1.0);
  MrfOptions copy;
  ASSERT_TRUE(SetMrfOptions(MrfOptionsMap(o), &copy).ok());
  EXPECT_EQ(MrfOptionsMap(copy), MrfOptionsMap(o));
  EXPECT_EQ(MrfOptionsMap(o).at("depth_sigma"), "0.05");
  auto st = SetMrfOptions({{"nope", "1"}}, &o);
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("nope"), std::string::npos);
  EXPECT_EQ(SetMrfOptions({{"words", "many"}}, &o).code(), absl::StatusCode::kInvalidArgument);
  GeometricOptions g;
  EXPECT_EQ(SetGeometricOptions({{"voxel_size", "0"}}, &g).code(),
            absl::StatusCode::kInvalidArgument);
  GeometricOptions fresh;
  ASSERT_TRUE(SetGeometricOptions({{"estimate_ground", "true"}}, &fresh).ok());
  EXPECT_TRUE(fresh.estimate_ground);
}

}  // namespace
}  // namespace percept::rgbd
