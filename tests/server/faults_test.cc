// Faults: a process killed (SIGKILL) in the middle of a model write leaves
// no partial version and every committed one loads; a full disk (a small
// tmpfs, mounted when the test runs as root) fails the training job with a
// clear error while the old version keeps serving; a corrupted model file
// marks only its version FAILED.
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "clients/cli/rpc.h"
#include "server/server.h"
#include "tests/server/test_util.h"

namespace percept::server {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::Message;
using testing::TempDir;
using testing::TinyPointwiseModel;
using testing::TwoPlanes;

std::unique_ptr<ModelStore> OpenStore(const fs::path& root) {
  ModelStore::Options options;
  options.root = root;
  auto store = ModelStore::Open(std::move(options));
  EXPECT_TRUE(store.ok()) << store.status();
  return store.ok() ? *std::move(store) : nullptr;
}

TEST(FaultsTest, KilledDuringAModelWriteLeavesNoPartialVersion) {
  TempDir dir;
  const fs::path root = dir.path() / "store";
  ASSERT_TRUE(OpenStore(root)->Commit("tiny", TinyPointwiseModel(2)).ok());
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {  // The model files are durable in .tmp/; die before the rename.
    ModelStore::Options options;
    options.root = root;
    options.before_publish = []() -> absl::Status {
      ::raise(SIGKILL);
      return absl::OkStatus();
    };
    auto store = ModelStore::Open(std::move(options));
    if (store.ok()) (void)(*store)->Commit("tiny", TinyPointwiseModel(3));
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the child was not killed";

  auto store = OpenStore(root);
  store->LoadAll();
  const auto versions = store->List(true);
  ASSERT_EQ(versions.size(), 1u) << "a partial version became visible";
  EXPECT_EQ(versions[0]->info.version(), 1u);
  EXPECT_EQ(versions[0]->info.state(), v1::ModelInfo::READY);
  EXPECT_TRUE(fs::is_empty(root / ".tmp")) << "the half-written version was not cleaned up";
  auto next = store->Commit("tiny", TinyPointwiseModel(2));
  ASSERT_TRUE(next.ok());
  EXPECT_EQ((*next)->info.version(), 3u) << "version 2 was allocated before the kill";
}

TEST(FaultsTest, CorruptedModelFileMarksOnlyThatVersionFailed) {
  TempDir dir;
  const fs::path root = dir.path() / "store";
  {
    auto store = OpenStore(root);
    ASSERT_TRUE(store->Commit("tiny", TinyPointwiseModel(2)).ok());
    ASSERT_TRUE(store->Commit("tiny", TinyPointwiseModel(2)).ok());
    ASSERT_TRUE(store->Commit("other", TinyPointwiseModel(2)).ok());
  }
  const fs::path damaged = root / "tiny" / "2" / "model.pb";
  std::string bytes;
  {
    std::ifstream in(damaged, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  bytes.resize(bytes.size() / 2);  // Torn write: half the file.
  testing::WriteFile(damaged, bytes);

  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.model_store = root.string();
  config.shutdown_grace_s = 1;
  auto server = *Server::Start(config);
  server->WaitUntilServing();
  auto stub = cli::Connect(server->address());
  v1::ListModelsRequest all;
  all.set_all_versions(true);
  v1::ListModelsResponse listed;
  grpc::ClientContext list_context;
  ASSERT_TRUE(stub->ListModels(&list_context, all, &listed).ok());
  ASSERT_EQ(listed.models_size(), 3);
  for (const auto& info : listed.models()) {
    const bool bad = info.name() == "tiny" && info.version() == 2;
    EXPECT_EQ(info.state(), bad ? v1::ModelInfo::FAILED : v1::ModelInfo::READY)
        << info.name() << ":" << info.version();
    if (bad) {
      EXPECT_TRUE(absl::StrContains(info.error(), "model.pb")) << info.error();
    }
  }
  v1::LabelRequest request;
  request.mutable_model()->set_name("tiny");
  *request.mutable_cloud()->mutable_cloud() = Message(TwoPlanes(1));
  v1::LabelResponse response;
  grpc::ClientContext label_context;
  ASSERT_TRUE(stub->Label(&label_context, request, &response).ok());
  EXPECT_EQ(response.model().version(), 1u) << "the latest READY version serves";
  request.mutable_model()->set_version(2);
  grpc::ClientContext pinned_context;
  EXPECT_EQ(stub->Label(&pinned_context, request, &response).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
}

// A tmpfs of `megabytes` at `path` for the test's lifetime; mounted() is
// false where mounting is not permitted (not root, no CAP_SYS_ADMIN).
class Tmpfs {
 public:
  Tmpfs(const fs::path& path, int megabytes) : path_(path) {
    fs::create_directories(path);
    const std::string options = "size=" + std::to_string(megabytes) + "m";
    mounted_ = ::mount("tmpfs", path.c_str(), "tmpfs", 0, options.c_str()) == 0;
  }
  ~Tmpfs() {
    if (mounted_) ::umount2(path_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }

 private:
  fs::path path_;
  bool mounted_ = false;
};

// Writes zeros into `path` until the file system is full.
void FillDisk(const fs::path& path) {
  std::ofstream out(path, std::ios::binary);
  const std::string block(64 << 10, '\0');
  while (out.write(block.data(), block.size()) && out.flush()) {
  }
}

TEST(FaultsTest, FullDiskFailsTheJobAndTheOldVersionKeepsServing) {
  TempDir dir;
  Tmpfs disk(dir.path() / "disk", 4);
  if (!disk.mounted()) GTEST_SKIP() << "mounting a tmpfs needs root (CAP_SYS_ADMIN); skipped";
  const fs::path root = dir.path() / "disk" / "store";
  ASSERT_TRUE(OpenStore(root)->Commit("planes", TinyPointwiseModel(2)).ok());
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.model_store = root.string();
  config.jobs_dir = (dir.path() / "jobs").string();  // Job records on a disk with room.
  config.shutdown_grace_s = 1;
  auto server = *Server::Start(config);
  server->WaitUntilServing();
  FillDisk(dir.path() / "disk" / "filler");

  auto stub = cli::Connect(server->address());
  v1::TrainRequest train;
  train.set_kind(v1::POINTWISE);
  train.set_model_name("planes");
  (*train.mutable_parameters())["max_iterations"] = "20";
  *train.add_clouds() = Message(TwoPlanes(1));
  *train.add_clouds() = Message(TwoPlanes(2));
  v1::Job job;
  grpc::ClientContext train_context;
  ASSERT_TRUE(stub->Train(&train_context, train, &job).ok());
  for (int i = 0; i < 600 && (job.state() == v1::Job::QUEUED || job.state() == v1::Job::RUNNING);
       ++i) {
    std::this_thread::sleep_for(100ms);
    grpc::ClientContext context;
    v1::GetJobRequest get;
    get.set_id(job.id());
    ASSERT_TRUE(stub->GetJob(&context, get, &job).ok());
  }
  ASSERT_EQ(job.state(), v1::Job::FAILED);
  EXPECT_EQ(job.error_code(), static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED))
      << job.error();
  EXPECT_TRUE(absl::StrContains(job.error(), "space")) << job.error();

  v1::LabelRequest request;
  request.mutable_model()->set_name("planes");
  *request.mutable_cloud()->mutable_cloud() = Message(TwoPlanes(3));
  v1::LabelResponse response;
  grpc::ClientContext label_context;
  ASSERT_TRUE(stub->Label(&label_context, request, &response).ok());
  EXPECT_EQ(response.model().version(), 1u);
  v1::ListModelsRequest all;
  all.set_all_versions(true);
  v1::ListModelsResponse listed;
  grpc::ClientContext list_context;
  ASSERT_TRUE(stub->ListModels(&list_context, all, &listed).ok());
  EXPECT_EQ(listed.models_size(), 1) << "no partial version after the failed commit";
  server->Shutdown();
}

}  // namespace
}  // namespace percept::server
