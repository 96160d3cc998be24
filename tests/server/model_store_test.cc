// The model store: versions, atomic commits, crash leftovers, corrupt
// files, restarts, deletes and name validation.
#include "server/store/model_store.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "server/base/durable_file.h"
#include "tests/server/test_util.h"

namespace percept::server {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;
using testing::TinyPointwiseModel;
using testing::WriteFile;

class ModelStoreTest : public ::testing::Test {
 protected:
  std::unique_ptr<ModelStore> Open(std::function<absl::Status()> before_publish = {}) {
    ModelStore::Options options;
    options.root = dir_.path() / "store";
    options.before_publish = std::move(before_publish);
    auto store = ModelStore::Open(std::move(options));
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? *std::move(store) : nullptr;
  }
  std::unique_ptr<ModelStore> Reopen() {
    auto store = Open();
    store->LoadAll();
    return store;
  }
  uint64_t Commit(ModelStore& store, const std::string& name, int classes = 2) {
    auto version = store.Commit(name, TinyPointwiseModel(classes));
    EXPECT_TRUE(version.ok()) << version.status();
    return version.ok() ? (*version)->info.version() : 0;
  }
  fs::path Root() const { return dir_.path() / "store"; }
  std::vector<std::string> Entries(const fs::path& dir) const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) {
      names.push_back(entry.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }

  TempDir dir_;
};

TEST_F(ModelStoreTest, CommitsIncreasingVersionsAndResolvesTheLatest) {
  auto store = Open();
  EXPECT_EQ(Commit(*store, "oak"), 1u);
  EXPECT_EQ(Commit(*store, "oak", 3), 2u);
  EXPECT_EQ(Commit(*store, "pine"), 1u);

  auto latest = store->Resolve({"oak", 0});
  ASSERT_TRUE(latest.ok()) << latest.status();
  EXPECT_EQ((*latest)->info.version(), 2u);
  EXPECT_EQ((*latest)->info.state(), v1::ModelInfo::READY);
  EXPECT_EQ((*latest)->info.class_names_size(), 3);
  EXPECT_GT((*latest)->info.size_bytes(), 0u);
  EXPECT_TRUE((*latest)->info.has_created());
  ASSERT_NE((*latest)->runtime, nullptr);
  EXPECT_TRUE((*latest)->runtime->CanLabel());

  auto pinned = store->Resolve({"oak", 1});
  ASSERT_TRUE(pinned.ok());
  EXPECT_EQ((*pinned)->info.class_names_size(), 2);
  EXPECT_EQ(store->List(false).size(), 2u);
  EXPECT_EQ(store->List(true).size(), 3u);

  EXPECT_EQ(Entries(Root() / "oak"),
            (std::vector<std::string>{".last_version", ".lock", "1", "2"}));
  EXPECT_EQ(Entries(Root() / "oak" / "2"), (std::vector<std::string>{"manifest.txt", "model.pb"}));
  auto manifest = ReadFileToString(Root() / "oak" / "2" / "manifest.txt");
  ASSERT_TRUE(manifest.ok());
  EXPECT_TRUE(absl::StrContains(*manifest, "kind: POINTWISE")) << *manifest;
  EXPECT_TRUE(absl::StrContains(*manifest, "version: 2")) << *manifest;
  EXPECT_TRUE(absl::StrContains(*manifest, "classes: c0, c1, c2")) << *manifest;
  EXPECT_TRUE(Entries(Root() / ".tmp").empty());
}

TEST_F(ModelStoreTest, UnknownNamesAndVersionsAreNotFound) {
  auto store = Open();
  Commit(*store, "oak");
  EXPECT_EQ(store->Resolve({"elm", 0}).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->Resolve({"oak", 9}).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->Delete({"elm", 0}).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->Delete({"oak", 9}).status().code(), absl::StatusCode::kNotFound);
}

TEST_F(ModelStoreTest, CrashBeforeRenameLeavesTheOldVersionServing) {
  {
    auto store = Open([] { return absl::AbortedError("simulated crash before rename"); });
    auto committed = store->Commit("oak", TinyPointwiseModel(2));
    EXPECT_EQ(committed.status().code(), absl::StatusCode::kAborted);
    EXPECT_EQ(store->Resolve({"oak", 0}).status().code(), absl::StatusCode::kNotFound);
  }
  {
    auto store = Reopen();
    EXPECT_EQ(Commit(*store, "oak"), 2u);  // Version 1 was assigned, never reused.
  }
  auto store = Open([] { return absl::AbortedError("simulated crash before rename"); });
  store->LoadAll();
  EXPECT_FALSE(store->Commit("oak", TinyPointwiseModel(5)).ok());
  // The half-written version sits in .tmp/, complete but unpublished.
  const auto leftovers = Entries(Root() / ".tmp");
  ASSERT_EQ(leftovers.size(), 1u);
  EXPECT_EQ(Entries(Root() / ".tmp" / leftovers[0]),
            (std::vector<std::string>{"manifest.txt", "model.pb"}));
  auto serving = store->Resolve({"oak", 0});
  ASSERT_TRUE(serving.ok()) << serving.status();
  EXPECT_EQ((*serving)->info.version(), 2u);
  EXPECT_EQ((*serving)->info.class_names_size(), 2);
  EXPECT_EQ(store->List(true).size(), 1u);

  store.reset();
  auto restarted = Reopen();
  EXPECT_TRUE(Entries(Root() / ".tmp").empty());
  EXPECT_EQ(restarted->List(true).size(), 1u);
  EXPECT_EQ((*restarted->Resolve({"oak", 0}))->info.version(), 2u);
}

TEST_F(ModelStoreTest, CorruptFileMarksOnlyThatVersionFailed) {
  {
    auto store = Open();
    Commit(*store, "oak");
    Commit(*store, "oak");
    Commit(*store, "pine");
  }
  WriteFile(Root() / "oak" / "2" / "model.pb", "\xff\xff\xff not a model");
  auto store = Reopen();

  auto failed = store->Find({"oak", 2});
  ASSERT_TRUE(failed.ok());
  EXPECT_EQ((*failed)->info.state(), v1::ModelInfo::FAILED);
  EXPECT_TRUE(absl::StrContains((*failed)->info.error(), "does not parse"))
      << (*failed)->info.error();
  EXPECT_EQ(store->Resolve({"oak", 2}).status().code(), absl::StatusCode::kFailedPrecondition);

  auto latest = store->Resolve({"oak", 0});
  ASSERT_TRUE(latest.ok()) << latest.status();
  EXPECT_EQ((*latest)->info.version(), 1u);
  EXPECT_TRUE(store->Resolve({"pine", 0}).ok());
  EXPECT_EQ(store->List(true).size(), 3u);
}

TEST_F(ModelStoreTest, ParsableModelWithBadParametersFails) {
  {
    auto store = Open();
    Commit(*store, "oak");
  }
  v1::Model model = TinyPointwiseModel(2);
  model.mutable_pointwise()->mutable_weights()->RemoveLast();
  WriteFile(Root() / "oak" / "1" / "model.pb", model.SerializeAsString());
  fs::remove(Root() / "oak" / "1" / "manifest.txt");
  fs::create_directories(Root() / "oak" / "2");  // A version directory without model.pb.
  auto store = Reopen();
  for (uint64_t version : {1u, 2u}) {
    auto found = store->Find({"oak", version});
    ASSERT_TRUE(found.ok());
    EXPECT_EQ((*found)->info.state(), v1::ModelInfo::FAILED);
    EXPECT_FALSE((*found)->info.error().empty());
  }
  const v1::ModelInfo& parsed = (*store->Find({"oak", 1}))->info;  // Its stored info is kept.
  EXPECT_EQ(parsed.kind(), v1::POINTWISE);
  EXPECT_EQ(parsed.class_names_size(), 2);
  EXPECT_TRUE(absl::StrContains(parsed.error(), "pointwise.weights")) << parsed.error();
  EXPECT_EQ((*store->Find({"oak", 2}))->info.error(), "model.pb is missing");
  EXPECT_EQ(store->Resolve({"oak", 0}).status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ((*store->Find({"oak", 0}))->info.version(), 2u);  // Newest, though failed.
}

TEST_F(ModelStoreTest, RestartLoadsEveryVersionBack) {
  {
    auto store = Open();
    Commit(*store, "oak", 2);
    Commit(*store, "oak", 3);
    Commit(*store, "pine", 4);
  }
  auto store = Open();
  EXPECT_EQ(store->Resolve({"oak", 0}).status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ((*store->Find({"oak", 1}))->info.state(), v1::ModelInfo::LOADING);
  store->LoadAll();
  const auto all = store->List(true);
  ASSERT_EQ(all.size(), 3u);
  for (const auto& version : all) EXPECT_EQ(version->info.state(), v1::ModelInfo::READY);
  EXPECT_EQ((*store->Resolve({"oak", 0}))->info.class_names_size(), 3);
  EXPECT_EQ((*store->Resolve({"pine", 1}))->info.class_names_size(), 4);
  EXPECT_EQ(Commit(*store, "oak"), 3u);
}

TEST_F(ModelStoreTest, VersionsStayMonotonicAfterDeletes) {
  auto store = Open();
  Commit(*store, "oak");
  Commit(*store, "oak");
  auto deleted = store->Delete({"oak", 2});
  ASSERT_TRUE(deleted.ok());
  EXPECT_EQ(*deleted, std::vector<uint64_t>{2});
  EXPECT_EQ(Commit(*store, "oak"), 3u);
  deleted = store->Delete({"oak", 0});
  ASSERT_TRUE(deleted.ok());
  EXPECT_EQ(*deleted, (std::vector<uint64_t>{1, 3}));
  EXPECT_EQ(store->Resolve({"oak", 0}).status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(store->List(true).empty());
  EXPECT_EQ(Commit(*store, "oak"), 4u);
  store->Delete({"oak", 0}).IgnoreError();
  store = Reopen();
  EXPECT_EQ(Commit(*store, "oak"), 5u);
}

TEST_F(ModelStoreTest, RequestsKeepTheirVersionWhileItIsDeleted) {
  auto store = Open();
  Commit(*store, "oak");
  auto held = store->Resolve({"oak", 0});
  ASSERT_TRUE(held.ok());
  ASSERT_TRUE(store->Delete({"oak", 0}).ok());
  EXPECT_FALSE(fs::exists(Root() / "oak" / "1"));
  EXPECT_TRUE((*held)->runtime->CanLabel());
  EXPECT_EQ((*held)->model->info().class_names_size(), 2);
}

TEST_F(ModelStoreTest, RejectsBadNamesAndUnloadableModels) {
  auto store = Open();
  for (const char* name : {"../evil", ".tmp", ".jobs", "a/b", ""}) {
    EXPECT_EQ(store->Commit(name, TinyPointwiseModel()).status().code(),
              absl::StatusCode::kInvalidArgument)
        << name;
  }
  EXPECT_FALSE(fs::exists(dir_.path() / "evil"));

  v1::Model no_params = TinyPointwiseModel();
  no_params.clear_pointwise();
  EXPECT_EQ(store->Commit("oak", no_params).status().code(), absl::StatusCode::kInvalidArgument);
  v1::Model mrf = TinyPointwiseModel();
  mrf.mutable_info()->set_kind(v1::RGBD_MRF);
  const auto status = store->Commit("oak", mrf).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);  // Pointwise parameters.
  EXPECT_EQ(status.message(), "rgbd_mrf: an RGBD_MRF model needs rgbd_mrf parameters");
  v1::Model cascade = TinyPointwiseModel();
  cascade.mutable_info()->set_kind(v1::CASCADE);
  EXPECT_EQ(store->Commit("oak", cascade).status().message(),
            "cascade: a CASCADE model needs cascade parameters");
  v1::Model unspecified = TinyPointwiseModel();
  unspecified.mutable_info()->set_kind(v1::MODEL_KIND_UNSPECIFIED);
  EXPECT_EQ(store->Commit("oak", unspecified).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(store->List(true).empty());
}

TEST_F(ModelStoreTest, IgnoresDirectoriesThatAreNotModels) {
  fs::create_directories(Root() / "not a name" / "1");
  fs::create_directories(Root() / "oak" / "notaversion");
  fs::create_directories(Root() / "oak" / "007");
  auto store = Reopen();
  EXPECT_TRUE(store->List(true).empty());
  EXPECT_EQ(Commit(*store, "oak"), 1u);
}

}  // namespace
}  // namespace percept::server
