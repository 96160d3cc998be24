// Train requests: every validation error answered at once, and the whole
// pipeline (read, split, train, validate, commit) on two synthetic planes.
#include "server/jobs/training.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "core/cloud/io.h"
#include "core/cloud/proto_convert.h"
#include "tests/server/test_util.h"

namespace percept::server {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;
using testing::TwoPlanes;

v1::PointCloud Message(const cloud::PointCloud& cloud) {
  v1::PointCloud message;
  cloud::ToProto(cloud, &message);
  return message;
}

class TrainingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(data_);
    ASSERT_TRUE(cloud::WritePcd(TwoPlanes(1), (data_ / "a.pcd").string()).ok());
    ASSERT_TRUE(cloud::WritePcd(TwoPlanes(2), (data_ / "b.pcd").string()).ok());
    testing::WriteFile(data_ / "planes.txt", "floor 1\nwall 2\n");
    testing::WriteFile(dir_.path() / "outside.pcd", "x");
    roots_ = *DataRoots::Create({data_.string()});
    ModelStore::Options options;
    options.root = dir_.path() / "store";
    store_ = *ModelStore::Open(std::move(options));
  }

  v1::TrainRequest Request() const {
    v1::TrainRequest request;
    request.set_kind(v1::POINTWISE);
    request.set_model_name("planes");
    (*request.mutable_parameters())["max_iterations"] = "60";
    return request;
  }

  absl::StatusCode PlanCode(const v1::TrainRequest& request) {
    return PlanTraining(request, roots_).status().code();
  }

  absl::StatusOr<JobManager::Outcome> Run(const v1::TrainRequest& request,
                                          const JobContext& job = {}) {
    auto plan = PlanTraining(request, roots_);
    if (!plan.ok()) return plan.status();
    return RunTraining(*plan, *store_, "job-test", job);
  }

  TempDir dir_;
  fs::path data_ = dir_.path() / "data";
  DataRoots roots_;
  std::unique_ptr<ModelStore> store_;
};

TEST_F(TrainingTest, RejectsBadRequestsAtOnceNamingTheField) {
  v1::TrainRequest request = Request();
  request.add_data_paths("a.pcd");
  ASSERT_TRUE(PlanTraining(request, roots_).ok());

  auto bad = request;
  bad.set_kind(v1::MODEL_KIND_UNSPECIFIED);
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kInvalidArgument);
  bad.set_kind(static_cast<v1::ModelKind>(42));
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kInvalidArgument);
  bad.set_kind(v1::RGBD_MRF);  // Implemented; max_iterations is a pointwise parameter.
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kInvalidArgument);
  bad.set_kind(v1::CASCADE);  // Implemented; max_iterations is not one of its keys.
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kInvalidArgument);

  bad = request;
  bad.set_model_name("../planes");
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kInvalidArgument);

  bad = request;
  (*bad.mutable_parameters())["bogus"] = "1";
  auto status = PlanTraining(bad, roots_).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(status.message(), "bogus")) << status;
  bad = request;
  (*bad.mutable_parameters())["l2"] = "minus one";
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kInvalidArgument);

  for (double fraction : {-0.1, 1.0, 2.0, std::nan("")}) {
    bad = request;
    bad.set_validation_fraction(fraction);
    EXPECT_EQ(PlanCode(bad), absl::StatusCode::kInvalidArgument) << fraction;
  }

  bad = request;
  bad.clear_data_paths();
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kInvalidArgument);
  // A CASCADE request may train from scans it simulates, and only then come without data.
  v1::TrainRequest simulated;
  simulated.set_kind(v1::CASCADE);
  simulated.set_model_name("objects");
  EXPECT_EQ(PlanCode(simulated), absl::StatusCode::kInvalidArgument);
  (*simulated.mutable_parameters())["sim_scans"] = "2";
  EXPECT_TRUE(PlanTraining(simulated, roots_).ok());

  bad = request;
  bad.add_data_paths("../outside.pcd");
  status = PlanTraining(bad, roots_).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kPermissionDenied);
  EXPECT_TRUE(absl::StartsWith(status.message(), "data_paths[1]: ")) << status;
  bad = request;
  bad.add_data_paths("missing.pcd");
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kNotFound);

  bad = request;
  cloud::PointCloud unlabeled = cloud::FromPoints({{0, 0, 0}, {1, 0, 0}});
  *bad.add_clouds() = Message(unlabeled);
  status = PlanTraining(bad, roots_).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StartsWith(status.message(), "clouds[0]: ")) << status;

  bad = request;
  v1::PointCloud truncated = Message(TwoPlanes());
  truncated.mutable_data()->resize(truncated.data().size() - 5);
  *bad.add_clouds() = truncated;
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kInvalidArgument);

  bad = request;
  bad.set_label_map_path("planes.txt");
  bad.mutable_label_map()->add_classes()->set_name("floor");
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kInvalidArgument);
  bad.clear_label_map();
  EXPECT_TRUE(PlanTraining(bad, roots_).ok());
  bad.set_label_map_path("../outside.pcd");
  EXPECT_EQ(PlanCode(bad), absl::StatusCode::kPermissionDenied);
}

TEST_F(TrainingTest, TrainsValidatesOnHeldOutFilesAndCommits) {
  v1::TrainRequest request = Request();
  request.add_data_paths("a.pcd");
  request.add_data_paths("b.pcd");
  request.set_label_map_path("planes.txt");
  request.set_validation_fraction(0.5);
  std::vector<std::string> stages;
  JobContext job;
  job.progress = [&](std::string_view stage, double, std::string_view) {
    if (stages.empty() || stages.back() != stage) stages.emplace_back(stage);
  };
  auto outcome = Run(request, job);
  ASSERT_TRUE(outcome.ok()) << outcome.status();
  EXPECT_EQ(outcome->model_version, 1u);
  const auto& m = outcome->metrics;
  EXPECT_GT(m.at("overall_accuracy"), 0.9);
  EXPECT_GT(m.at("macro_f1"), 0.9);
  EXPECT_GT(m.at("f1/floor"), 0.9);
  EXPECT_GT(m.at("f1/wall"), 0.9);
  EXPECT_EQ(m.at("validation_points"), static_cast<double>(TwoPlanes(2).size()));
  EXPECT_EQ(m.at("training_points"), static_cast<double>(TwoPlanes(1).size()));
  EXPECT_EQ(stages.front(), "reading");
  EXPECT_NE(std::find(stages.begin(), stages.end(), "optimizing"), stages.end());
  EXPECT_NE(std::find(stages.begin(), stages.end(), "validating"), stages.end());
  EXPECT_EQ(stages.back(), "committing");

  auto version = store_->Resolve({"planes", 0});
  ASSERT_TRUE(version.ok());
  const v1::ModelInfo& info = (*version)->info;
  EXPECT_EQ(info.kind(), v1::POINTWISE);
  EXPECT_EQ(info.job_id(), "job-test");
  EXPECT_EQ(info.training_data_digest().size(), 64u);
  EXPECT_EQ(std::vector<std::string>(info.class_names().begin(), info.class_names().end()),
            (std::vector<std::string>{"floor", "wall"}));
  EXPECT_EQ(info.hyper_parameters().at("max_iterations"), "60");
  EXPECT_EQ(info.hyper_parameters().at("validation_fraction"), "0.5");
  EXPECT_DOUBLE_EQ(info.validation_metrics().at("overall_accuracy"), m.at("overall_accuracy"));
  EXPECT_EQ((*version)->model->label_map().classes_size(), 2);

  // Same inputs, same digest; the next run commits version 2.
  auto again = Run(request);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->model_version, 2u);
  EXPECT_EQ((*store_->Resolve({"planes", 2}))->info.training_data_digest(),
            info.training_data_digest());
}

TEST_F(TrainingTest, OneInlineCloudHoldsOutRandomPointsAndUsesIdentityClasses) {
  v1::TrainRequest request = Request();
  *request.add_clouds() = Message(TwoPlanes(3, 0.1, 7, 9));
  request.set_validation_fraction(0.25);
  auto outcome = Run(request);
  ASSERT_TRUE(outcome.ok()) << outcome.status();
  const double total = static_cast<double>(TwoPlanes().size());
  EXPECT_NEAR(outcome->metrics.at("validation_points") / total, 0.25, 0.05);
  EXPECT_EQ(outcome->metrics.at("validation_points") + outcome->metrics.at("training_points"),
            total);
  EXPECT_GT(outcome->metrics.at("overall_accuracy"), 0.9);
  auto info = (*store_->Resolve({"planes", 0}))->info;
  EXPECT_EQ(std::vector<std::string>(info.class_names().begin(), info.class_names().end()),
            (std::vector<std::string>{"7", "9"}));
}

TEST_F(TrainingTest, CancelledJobCommitsNothing) {
  v1::TrainRequest request = Request();
  request.add_data_paths("a.pcd");
  JobContext job;
  job.cancel.Cancel();
  auto outcome = Run(request, job);
  EXPECT_EQ(outcome.status().code(), absl::StatusCode::kCancelled);
  EXPECT_TRUE(store_->List(true).empty());
}

TEST_F(TrainingTest, LabelsOutsideTheMapLeaveNothingToTrainOn) {
  v1::TrainRequest request = Request();
  *request.add_clouds() = Message(TwoPlanes(1, 0.2, 5, 6));
  auto* c = request.mutable_label_map()->add_classes();
  c->set_name("other");
  c->add_source_ids(99);
  EXPECT_EQ(Run(request).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace percept::server
