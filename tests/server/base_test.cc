// Status mapping, the bounded worker pool, data-root confinement, SHA-256
// and model names.
#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "server/base/data_roots.h"
#include "server/base/sha256.h"
#include "server/base/status.h"
#include "server/base/worker_pool.h"
#include "server/store/model_ref.h"
#include "tests/server/test_util.h"

namespace percept::server {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;
using testing::WriteFile;

TEST(StatusMappingTest, KeepsCodeAndMessage) {
  const std::pair<absl::Status, grpc::StatusCode> cases[] = {
      {absl::InvalidArgumentError("cloud.point_step: too small"), grpc::INVALID_ARGUMENT},
      {absl::NotFoundError("model 'x' not found"), grpc::NOT_FOUND},
      {absl::FailedPreconditionError("wrong kind"), grpc::FAILED_PRECONDITION},
      {absl::ResourceExhaustedError("queue full"), grpc::RESOURCE_EXHAUSTED},
      {absl::UnavailableError("loading"), grpc::UNAVAILABLE},
      {absl::CancelledError("cancelled"), grpc::CANCELLED},
      {absl::DeadlineExceededError("late"), grpc::DEADLINE_EXCEEDED},
      {absl::PermissionDeniedError("outside"), grpc::PERMISSION_DENIED},
      {absl::UnimplementedError("model kind AMN is not implemented yet"), grpc::UNIMPLEMENTED},
      {absl::InternalError("bug"), grpc::INTERNAL},
      {absl::AbortedError("interrupted"), grpc::ABORTED},
  };
  for (const auto& [status, code] : cases) {
    const grpc::Status mapped = ToGrpcStatus(status);
    EXPECT_EQ(mapped.error_code(), code) << status;
    EXPECT_EQ(mapped.error_message(), std::string(status.message()));
  }
  EXPECT_TRUE(ToGrpcStatus(absl::OkStatus()).ok());
  EXPECT_EQ(ToGrpcStatus(absl::Status(static_cast<absl::StatusCode>(99), "odd")).error_code(),
            grpc::UNKNOWN);
}

TEST(StatusMappingTest, ExceptionsBecomeInternal) {
  const absl::Status status =
      CatchExceptions("Label", []() -> absl::Status { throw std::runtime_error("pcl exploded"); });
  EXPECT_EQ(status.code(), absl::StatusCode::kInternal);
  EXPECT_EQ(status.message(), "Label: pcl exploded");
  EXPECT_EQ(Annotate(absl::NotFoundError("gone"), "cloud").message(), "cloud: gone");
  EXPECT_TRUE(Annotate(absl::OkStatus(), "cloud").ok());
}

// Blocks tasks until released.
class Gate {
 public:
  void Wait() {
    std::unique_lock lock(mu_);
    ++waiting_;
    cv_.notify_all();
    cv_.wait(lock, [this] { return open_; });
  }
  void WaitForWaiters(int n) {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return waiting_ >= n; });
  }
  void Open() {
    std::lock_guard lock(mu_);
    open_ = true;
    cv_.notify_all();
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  int waiting_ = 0;
  bool open_ = false;
};

TEST(WorkerPoolTest, RefusesAtOnceWhenTheQueueIsFull) {
  Gate gate;
  std::atomic<int> ran{0};
  {
    WorkerPool pool("compute", /*threads=*/1, /*queue_capacity=*/1);
    ASSERT_TRUE(pool.TrySubmit([&] {
      gate.Wait();
      ++ran;
    }));
    gate.WaitForWaiters(1);
    EXPECT_TRUE(pool.TrySubmit([&] { ++ran; }));   // Waits in the queue.
    EXPECT_FALSE(pool.TrySubmit([&] { ++ran; }));  // Queue full.
    EXPECT_EQ(pool.queued(), 1);
    EXPECT_EQ(pool.busy(), 1);
    gate.Open();
  }
  EXPECT_EQ(ran.load(), 2);
}

TEST(WorkerPoolTest, BoundsEachLaneOnItsOwn) {
  Gate gate;
  {
    WorkerPool pool("compute", /*threads=*/1, /*queue_capacity=*/1);
    ASSERT_TRUE(pool.TrySubmit("CompleteOcclusions", [&] { gate.Wait(); }));
    gate.WaitForWaiters(1);
    EXPECT_TRUE(pool.TrySubmit("CompleteOcclusions", [] {}));
    EXPECT_FALSE(pool.TrySubmit("CompleteOcclusions", [] {}));  // Its lane is full ...
    EXPECT_TRUE(pool.TrySubmit("Label", [] {}));                // ... Label's is not.
    EXPECT_FALSE(pool.TrySubmit("Label", [] {}));
    EXPECT_EQ(pool.queued("CompleteOcclusions"), 1);
    EXPECT_EQ(pool.queued("Label"), 1);
    EXPECT_EQ(pool.queued(), 2);
    const std::map<std::string, int> expected{{"CompleteOcclusions", 1}, {"Label", 1}};
    EXPECT_EQ(pool.QueuedByLane(), expected);
    gate.Open();
  }
}

TEST(WorkerPoolTest, ServesTheLanesInTurn) {
  Gate gate;
  std::mutex mu;
  std::vector<std::string> order;
  auto record = [&](std::string what) {
    return [&, what] {
      std::lock_guard lock(mu);
      order.push_back(what);
    };
  };
  {
    WorkerPool pool("compute", /*threads=*/1, /*queue_capacity=*/3);
    ASSERT_TRUE(pool.TrySubmit("gate", [&] { gate.Wait(); }));
    gate.WaitForWaiters(1);
    for (const char* task : {"A1", "A2", "A3"}) ASSERT_TRUE(pool.TrySubmit("A", record(task)));
    ASSERT_TRUE(pool.TrySubmit("B", record("B1")));
    gate.Open();
  }
  const std::vector<std::string> expected{"A1", "B1", "A2", "A3"};
  EXPECT_EQ(order, expected);
}

class DataRootsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = dir_.path() / "data";
    outside_ = dir_.path() / "secret.txt";
    WriteFile(root_ / "scans" / "a.pcd", "inside");
    WriteFile(outside_, "outside");
    fs::create_symlink(outside_, root_ / "link.pcd");
    fs::create_directory_symlink(dir_.path(), root_ / "up");
    auto roots = DataRoots::Create({root_.string()});
    ASSERT_TRUE(roots.ok()) << roots.status();
    roots_ = *roots;
  }

  absl::StatusCode CodeOf(const std::string& path) {
    return roots_.Resolve(path, "data_paths[0]").status().code();
  }

  TempDir dir_;
  fs::path root_, outside_;
  DataRoots roots_;
};

TEST_F(DataRootsTest, ResolvesFilesInsideARoot) {
  auto relative = roots_.Resolve("scans/a.pcd", "f");
  ASSERT_TRUE(relative.ok()) << relative.status();
  EXPECT_EQ(*relative, fs::canonical(root_ / "scans" / "a.pcd"));
  EXPECT_TRUE(roots_.Resolve((root_ / "scans" / "a.pcd").string(), "f").ok());
  EXPECT_TRUE(roots_.Resolve("scans/../scans/a.pcd", "f").ok());
}

TEST_F(DataRootsTest, RefusesEscapesByDotDotAbsolutePathsAndSymlinks) {
  EXPECT_EQ(CodeOf("../secret.txt"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(CodeOf("scans/../../secret.txt"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(CodeOf(outside_.string()), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(CodeOf("/etc/passwd"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(CodeOf("link.pcd"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(CodeOf("up/secret.txt"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(CodeOf("../nonexistent"), absl::StatusCode::kPermissionDenied);
  const auto status = roots_.Resolve("../secret.txt", "data_paths[3]").status();
  EXPECT_EQ(status.message(), "data_paths[3]: '../secret.txt' is outside the server's data roots");
}

TEST_F(DataRootsTest, NamesMissingFilesDirectoriesAndEmptyPaths) {
  EXPECT_EQ(CodeOf("scans/missing.pcd"), absl::StatusCode::kNotFound);
  EXPECT_EQ(CodeOf("scans"), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(CodeOf(""), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(CodeOf(std::string("a\0b", 3)), absl::StatusCode::kInvalidArgument);
}

TEST_F(DataRootsTest, WithoutRootsEveryPathIsRefused) {
  EXPECT_EQ(DataRoots().Resolve("scans/a.pcd", "f").status().code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_FALSE(DataRoots::Create({(dir_.path() / "missing").string()}).ok());
  EXPECT_FALSE(DataRoots::Create({outside_.string()}).ok());
}

TEST(Sha256Test, MatchesKnownDigestsForStringsAndFiles) {
  Sha256 abc;
  abc.Update("abc");
  EXPECT_EQ(abc.HexDigest(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  Sha256 empty;
  EXPECT_EQ(empty.HexDigest(), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  TempDir dir;
  const std::string big(200000, 'x');
  WriteFile(dir.path() / "f", big);
  Sha256 from_file, from_string;
  ASSERT_TRUE(from_file.UpdateFile(dir.path() / "f").ok());
  from_string.Update(big);
  EXPECT_EQ(from_file.HexDigest(), from_string.HexDigest());
  EXPECT_EQ(Sha256().UpdateFile(dir.path() / "missing").code(), absl::StatusCode::kNotFound);
}

TEST(ModelNameTest, AcceptsOnlySafeNames) {
  for (const std::string& name : {std::string("oakland"), std::string("a"), std::string("A.b_c-9"),
                                  std::string("0model"), std::string(64, 'm')}) {
    EXPECT_TRUE(ValidateModelName(name, "model_name").ok()) << name;
  }
  for (const std::string& name :
       {std::string(), std::string(".hidden"), std::string(".."), std::string("../x"),
        std::string("a/b"), std::string("a\\b"), std::string("-x"), std::string("_x"),
        std::string("a b"), std::string(65, 'm'), std::string("a\0b", 3),
        std::string("caf\xc3\xa9")}) {
    const absl::Status status = ValidateModelName(name, "model_name");
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << name;
    EXPECT_TRUE(absl::StartsWith(status.message(), "model_name: ")) << status;
  }
}

TEST(ModelNameTest, ParsesPinnedVersions) {
  v1::ModelRef ref;
  ref.set_name("oak:3");
  auto key = ParseModelRef(ref, "model");
  ASSERT_TRUE(key.ok()) << key.status();
  EXPECT_EQ(key->name, "oak");
  EXPECT_EQ(key->version, 3u);
  EXPECT_EQ(key->ToString(), "oak:3");
  ref.set_version(3);
  EXPECT_TRUE(ParseModelRef(ref, "model").ok());
  ref.set_version(4);
  EXPECT_EQ(ParseModelRef(ref, "model").status().code(), absl::StatusCode::kInvalidArgument);
  for (const char* bad : {"oak:0", "oak:x", "oak:", "oak:+3", ":3", "../oak:1"}) {
    ref.set_name(bad);
    ref.set_version(0);
    EXPECT_EQ(ParseModelRef(ref, "model").status().code(), absl::StatusCode::kInvalidArgument)
        << bad;
  }
  ref.set_name("oak");
  ref.set_version(7);
  key = ParseModelRef(ref, "model");
  ASSERT_TRUE(key.ok());
  EXPECT_EQ(key->version, 7u);
}

}  // namespace
}  // namespace percept::server
