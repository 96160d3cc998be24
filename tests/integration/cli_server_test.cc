// End to end through the wire: perceptd on a free loopback port with a
// temporary model store, driven by the percept CLI and the Python client.
// Each test starts its own server and trains on a small synthetic demo
// street (core/sim), so tests are independent and finish in seconds.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/cloud/io.h"
#include "core/sim/demo_scene.h"
#include "tests/integration/process.h"

namespace percept {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::Perceptd;
using testing::RunResult;

std::string EnvOr(const char* name, const char* fallback) {
  const char* value = std::getenv(name);
  return value && *value ? value : fallback;
}

std::string BinaryRoot() { return EnvOr("PERCEPT_BINARY_ROOT", PERCEPT_DEFAULT_BINARY_ROOT); }
std::string SourceRoot() { return EnvOr("PERCEPT_SOURCE_ROOT", PERCEPT_DEFAULT_SOURCE_ROOT); }
std::string LabelMapPath() { return SourceRoot() + "/data/label_maps/oakland5.txt"; }

std::string Describe(const RunResult& r) {
  return "exit " + std::to_string(r.exit_code) + (r.timed_out ? " (timed out)" : "") +
         "\n--- stdout\n" + r.out + "--- stderr\n" + r.err;
}

std::vector<int32_t> Labels(const std::string& path) {
  auto cloud = cloud::ReadPcd(path);
  EXPECT_TRUE(cloud.ok()) << cloud.status();
  if (!cloud.ok()) return {};
  auto labels = cloud::ReadIntField(*cloud, "label");
  EXPECT_TRUE(labels.ok()) << labels.status();
  return labels.ok() ? *labels : std::vector<int32_t>{};
}

class CliServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir("percept-it-");
    ASSERT_FALSE(dir_.empty());
    store_ = dir_ + "/store";
    std::filesystem::create_directories(store_);
    StartServer();
  }

  void TearDown() override {
    server_.reset();
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }

  void StartServer() {
    std::string error;
    data_root_ = dir_ + "/data";
    std::filesystem::create_directories(data_root_);
    server_ = Perceptd::Start(BinaryRoot() + "/bin/perceptd", store_, {"--data-root", data_root_},
                              dir_ + "/perceptd" + std::to_string(starts_++) + ".log", 20, &error);
    ASSERT_TRUE(server_) << error;
  }

  // percept --server ADDR args...
  RunResult Cli(std::vector<std::string> args, double timeout_s = 30) {
    args.insert(args.begin(), {BinaryRoot() + "/bin/percept", "--server", server_->address()});
    return testing::Run(args, timeout_s, dir_);
  }

  // A small demo street (about 20k points) written as PCD.
  std::string DemoScene(uint64_t seed) {
    sim::DemoSceneOptions options;
    options.seed = seed;
    options.length = 16;
    options.point_spacing = 0.15;
    const std::string path = dir_ + "/demo" + std::to_string(seed) + ".pcd";
    EXPECT_TRUE(cloud::WritePcd(sim::MakeDemoStreet(options), path).ok());
    return path;
  }

  RunResult Train(const std::string& name, const std::string& data, bool wait = true,
                  const std::string& kind = "pointwise",
                  const std::vector<std::string>& params = {"max_iterations=100"}) {
    std::vector<std::string> args = {"train",  "--kind", kind,          "--name",      name,
                                     "--data", data,     "--label-map", LabelMapPath()};
    for (const auto& param : params) args.insert(args.end(), {"--param", param});
    if (wait) args.push_back("--wait");
    return Cli(args, 50);
  }

  void TrainDemo(const std::string& name = "demo") {
    const RunResult r = Train(name, DemoScene(1));
    ASSERT_EQ(r.exit_code, 0) << Describe(r) << server_->Log();
  }

  std::string dir_, store_, data_root_;
  std::unique_ptr<Perceptd> server_;
  int starts_ = 0;
};

TEST_F(CliServerTest, HealthReportsServing) {
  const RunResult r = Cli({"health"});
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_THAT(r.out, HasSubstr("server                 SERVING"));
  EXPECT_THAT(r.out, HasSubstr("percept.v1.Perception  SERVING"));
}

TEST_F(CliServerTest, TrainWaitShowsProgressAndMetricsAndStoresTheModel) {
  const RunResult r = Train("demo", DemoScene(1));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_THAT(r.out, HasSubstr("SUCCEEDED: model demo version 1"));
  EXPECT_THAT(r.err, HasSubstr("100%"));

  const RunResult list = Cli({"models", "list"});
  ASSERT_EQ(list.exit_code, 0) << Describe(list);
  EXPECT_THAT(list.out, HasSubstr("demo"));
  EXPECT_THAT(list.out, HasSubstr("pointwise"));

  const RunResult show = Cli({"models", "show", "demo", "--json"});
  ASSERT_EQ(show.exit_code, 0) << Describe(show);
  const auto info = nlohmann::json::parse(show.out);
  EXPECT_EQ(info["name"], "demo");
  EXPECT_EQ(info["version"], "1");  // uint64 is a string in proto3 JSON.
  EXPECT_EQ(info["kind"], "POINTWISE");
  EXPECT_EQ(info["state"], "READY");
  EXPECT_EQ(info["class_names"],
            nlohmann::json({"wire", "pole", "facade", "ground", "vegetation"}));
}

TEST_F(CliServerTest, TrainWithoutWaitPrintsTheJobIdThatJobsCommandsFollow) {
  const RunResult r = Train("demo", DemoScene(1), /*wait=*/false);
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  const std::string id = r.out.substr(0, r.out.find('\n'));
  ASSERT_FALSE(id.empty());
  EXPECT_EQ(r.out, id + "\n");

  const RunResult watch = Cli({"jobs", "watch", id}, 50);
  ASSERT_EQ(watch.exit_code, 0) << Describe(watch);
  EXPECT_THAT(watch.out, HasSubstr("SUCCEEDED"));
  const RunResult show = Cli({"jobs", "show", id});
  ASSERT_EQ(show.exit_code, 0) << Describe(show);
  EXPECT_THAT(show.out, HasSubstr("SUCCEEDED"));
  EXPECT_THAT(show.out, HasSubstr("model version:  1"));
  const RunResult list = Cli({"jobs", "list"});
  ASSERT_EQ(list.exit_code, 0) << Describe(list);
  EXPECT_THAT(list.out, HasSubstr(id));
}

TEST_F(CliServerTest, TrainServerSideReadsPathsUnderTheDataRoot) {
  std::filesystem::rename(DemoScene(1), data_root_ + "/street.pcd");
  const RunResult r = Cli({"train", "--kind", "pointwise", "--name", "remote", "--data",
                           "street.pcd", "--label-map", LabelMapPath(), "--server-side", "--wait"},
                          50);
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_THAT(r.out, HasSubstr("SUCCEEDED: model remote version 1"));

  const RunResult outside = Cli({"train", "--kind", "pointwise", "--name", "x", "--data",
                                 store_ + "/../outside.pcd", "--server-side", "--wait"});
  EXPECT_EQ(outside.exit_code, 2) << Describe(outside);
  EXPECT_THAT(outside.err, HasSubstr("error: "));
}

TEST_F(CliServerTest, CancelledJobIsReportedAsCancelled) {
  sim::DemoSceneOptions options;  // The full street: long enough to cancel.
  const std::string big = dir_ + "/big.pcd";
  ASSERT_TRUE(cloud::WritePcd(sim::MakeDemoStreet(options), big).ok());
  const RunResult r = Train("slow", big, /*wait=*/false);
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  const std::string id = r.out.substr(0, r.out.find('\n'));
  const RunResult cancel = Cli({"jobs", "cancel", id});
  ASSERT_EQ(cancel.exit_code, 0) << Describe(cancel);
  const RunResult watch = Cli({"jobs", "watch", id}, 50);
  EXPECT_EQ(watch.exit_code, 2) << Describe(watch);
  EXPECT_THAT(watch.err, HasSubstr("CANCELLED"));
  const RunResult list = Cli({"models", "list"});
  EXPECT_THAT(list.out, Not(HasSubstr("slow")));
}

TEST_F(CliServerTest, ModelsExportImportAndDelete) {
  TrainDemo();
  const std::string file = dir_ + "/demo.model";
  const RunResult exported = Cli({"models", "export", "demo", file});
  ASSERT_EQ(exported.exit_code, 0) << Describe(exported);
  ASSERT_GT(std::filesystem::file_size(file), 100u);

  const RunResult copy = Cli({"models", "import", file, "--name", "copy"});
  ASSERT_EQ(copy.exit_code, 0) << Describe(copy);
  EXPECT_THAT(copy.out, HasSubstr("as copy:1"));
  const RunResult again = Cli({"models", "import", file, "--json"});
  ASSERT_EQ(again.exit_code, 0) << Describe(again);
  EXPECT_EQ(nlohmann::json::parse(again.out)["version"], "2");

  const RunResult list = Cli({"models", "list", "--json"});
  ASSERT_EQ(list.exit_code, 0) << Describe(list);
  const auto listed = nlohmann::json::parse(list.out);
  std::set<std::string> names;
  for (const auto& m : listed["models"]) names.insert(m["name"].get<std::string>());
  EXPECT_EQ(names, (std::set<std::string>{"copy", "demo"}));

  const RunResult deleted = Cli({"models", "delete", "copy"});
  ASSERT_EQ(deleted.exit_code, 0) << Describe(deleted);
  EXPECT_THAT(deleted.out, HasSubstr("deleted copy:1"));
  EXPECT_THAT(Cli({"models", "list"}).out, Not(HasSubstr("copy")));
  const RunResult gone = Cli({"models", "show", "copy"});
  EXPECT_EQ(gone.exit_code, 2) << Describe(gone);
  EXPECT_THAT(gone.err, HasSubstr("NOT_FOUND"));
}

TEST_F(CliServerTest, LabelWritesLabeledPcdClassNamesAndPng) {
  TrainDemo();
  const std::string in = DemoScene(2), out = dir_ + "/labeled.pcd", png = dir_ + "/labeled.png";
  const RunResult r = Cli({"label", "--model", "demo:1", "--in", in, "--out", out, "--png", png});
  ASSERT_EQ(r.exit_code, 0) << Describe(r);

  auto input = cloud::ReadPcd(in);
  auto labeled = cloud::ReadPcd(out);
  ASSERT_TRUE(input.ok() && labeled.ok());
  ASSERT_EQ(labeled->size(), input->size());
  ASSERT_TRUE(labeled->HasField("confidence"));
  EXPECT_EQ(labeled->FindField("label")->datatype, cloud::DataType::kInt32);
  EXPECT_EQ(labeled->FindField("confidence")->datatype, cloud::DataType::kFloat32);
  const std::vector<int32_t> labels = Labels(out);
  std::set<int32_t> distinct(labels.begin(), labels.end());
  EXPECT_GE(distinct.size(), 3u);
  for (int32_t l : distinct) EXPECT_TRUE(l >= -1 && l < 5) << l;
  auto confidence = cloud::ReadFloatField(*labeled, "confidence");
  ASSERT_TRUE(confidence.ok());
  for (float c : *confidence) ASSERT_TRUE(c >= 0 && c <= 1) << c;
  EXPECT_EQ(testing::ReadFile(out + ".classes.txt"), "wire\npole\nfacade\nground\nvegetation\n");

  const cv::Mat image = cv::imread(png);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 1600);

  const RunResult render = Cli({"render", "--in", out, "--out", dir_ + "/again.png"});
  ASSERT_EQ(render.exit_code, 0) << Describe(render);
  EXPECT_THAT(render.out, HasSubstr("by class"));
}

TEST_F(CliServerTest, EvalJsonIsExactlyOneObjectWithTheScores) {
  TrainDemo();
  const std::string held_out = DemoScene(2);
  const RunResult r = Cli({"eval", "--model", "demo", "--data", held_out, "--json"});
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  nlohmann::json report;
  ASSERT_NO_THROW(report = nlohmann::json::parse(r.out)) << r.out;  // Rejects trailing text.
  ASSERT_TRUE(report.is_object());
  for (const char* key : {"overall_accuracy", "macro_f1", "per_class", "confusion", "class_names",
                          "seconds", "model", "files", "points"}) {
    EXPECT_TRUE(report.contains(key)) << key;
  }
  EXPECT_GT(report["overall_accuracy"].get<double>(), 0.85);
  EXPECT_GT(report["macro_f1"].get<double>(), 0.5);
  EXPECT_GT(report["seconds"]["total"].get<double>(), 0);
  EXPECT_GT(report["seconds"]["infer"].get<double>(), 0);
  EXPECT_LE(report["seconds"]["infer"].get<double>(), report["seconds"]["total"].get<double>());
  EXPECT_GT(report["seconds"]["train"].get<double>(), 0);
  EXPECT_FALSE(report.contains("reduction_ratio"));  // pointwise trains on every point.
  EXPECT_EQ(report["model"]["name"], "demo");
  EXPECT_EQ(report["model"]["version"], 1);
  const auto names = report["class_names"].get<std::vector<std::string>>();
  ASSERT_EQ(names.size(), 5u);
  int64_t confusion_total = 0;
  for (const auto& row : report["confusion"]) {
    ASSERT_EQ(row.size(), 5u);
    for (const auto& count : row) confusion_total += count.get<int64_t>();
  }
  int64_t support = 0;
  for (const auto& name : names) {
    const auto& c = report["per_class"][name];
    for (const char* key : {"precision", "recall", "f1", "support"}) {
      EXPECT_TRUE(c.contains(key)) << name << "." << key;
    }
    support += c["support"].get<int64_t>();
  }
  EXPECT_EQ(support, report["points"].get<int64_t>());
  EXPECT_LE(confusion_total, support);
  EXPECT_GT(confusion_total, support * 9 / 10);
  ASSERT_EQ(report["files"].size(), 1u);
  EXPECT_EQ(report["files"][0]["points"], cloud::ReadPcd(held_out)->size());

  const RunResult table =
      Cli({"eval", "--model", "demo", "--data", held_out, "--label-map", LabelMapPath()});
  ASSERT_EQ(table.exit_code, 0) << Describe(table);
  EXPECT_THAT(table.out, HasSubstr("overall accuracy"));
  EXPECT_THAT(table.out, HasSubstr("vegetation"));
}

TEST_F(CliServerTest, PythonExampleChecksHealthListsModelsAndLabels) {
  TrainDemo();
  const std::string scene = DemoScene(3);
  const RunResult r = testing::Run({"/usr/bin/python3", SourceRoot() + "/clients/python/example.py",
                                    "--server", server_->address(), "--model", "demo", scene},
                                   40, dir_, {"PERCEPT_PY_STUBS=" + BinaryRoot() + "/python"});
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  const size_t points = cloud::ReadPcd(scene)->size();
  EXPECT_THAT(r.out, HasSubstr("health: SERVING"));
  EXPECT_THAT(r.out, HasSubstr("models: 1\n  demo:1 classes=wire,pole,facade,ground,vegetation"));
  EXPECT_THAT(r.out, HasSubstr("labeled " + std::to_string(points) + " points"));
  EXPECT_THAT(r.out, HasSubstr("ground"));
  EXPECT_THAT(r.out, HasSubstr("mean confidence: 0."));

  const RunResult unknown =
      testing::Run({"/usr/bin/python3", SourceRoot() + "/clients/python/example.py", "--server",
                    server_->address(), "--model", "nosuch", scene},
                   40, dir_, {"PERCEPT_PY_STUBS=" + BinaryRoot() + "/python"});
  EXPECT_NE(unknown.exit_code, 0) << Describe(unknown);
  EXPECT_THAT(unknown.err, HasSubstr("error: NOT_FOUND"));
}

TEST_F(CliServerTest, PythonReaderMatchesEveryPcdEncoding) {
  sim::DemoSceneOptions options;
  options.length = 40;
  options.point_spacing = 0.3;
  const cloud::PointCloud scene = sim::MakeDemoStreet(options);
  const cloud::Points points = *cloud::ReadPoints(scene);
  const std::vector<int32_t> labels = *cloud::ReadIntField(scene, "label");
  const std::set<int32_t> distinct(labels.begin(), labels.end());
  ASSERT_EQ(distinct.size(), 5u);  // Every class is present.
  double sum = 0;
  for (const auto& p : points) sum += p.sum();
  const std::string expected =
      absl::StrCat(points.size(), " ['confidence', 'label', 'x', 'y', 'z'] ",
                   absl::StrFormat("%.2f", sum), " [", absl::StrJoin(distinct, ", "), "]\n");

  for (auto [encoding, name] : {std::pair{cloud::PcdEncoding::kAscii, "ascii"},
                                {cloud::PcdEncoding::kBinary, "binary"},
                                {cloud::PcdEncoding::kBinaryCompressed, "compressed"}}) {
    const std::string path = dir_ + "/" + name + ".pcd";
    ASSERT_TRUE(cloud::WritePcd(scene, path, encoding).ok());
    const RunResult r =
        testing::Run({"/usr/bin/python3", "-c",
                      "import sys; sys.path.insert(0, sys.argv[1]); import percept_client as pc; "
                      "p = pc.read_pcd(sys.argv[2]); "
                      "print(len(p.xyz()), sorted(p.fields), '%.2f' % p.xyz().astype('f8').sum(), "
                      "sorted(set(p.fields['label'].tolist())))",
                      SourceRoot() + "/clients/python", path},
                     20, dir_, {"PERCEPT_PY_STUBS=" + BinaryRoot() + "/python"});
    ASSERT_EQ(r.exit_code, 0) << name << ": " << Describe(r);
    EXPECT_EQ(r.out, expected) << name;
  }
}

TEST_F(CliServerTest, AmnTrainsLabelsAndEvalReportsItsReductionAndTimes) {
  const std::string train = DemoScene(1);
  const RunResult trained =
      Train("street", train, /*wait=*/true, "amn", {"samples_per_class=500", "trees=20"});
  ASSERT_EQ(trained.exit_code, 0) << Describe(trained) << server_->Log();
  EXPECT_THAT(trained.out, HasSubstr("SUCCEEDED: model street version 1"));

  const RunResult show = Cli({"models", "show", "street", "--json"});
  ASSERT_EQ(show.exit_code, 0) << Describe(show);
  const auto info = nlohmann::json::parse(show.out);
  EXPECT_EQ(info["kind"], "AMN");
  EXPECT_EQ(info["hyper_parameters"]["samples_per_class"], "500");
  const double nodes = info["training_stats"]["network_nodes"].get<double>();
  const double points = info["training_stats"]["input_points"].get<double>();
  EXPECT_GT(nodes, 0);
  EXPECT_LT(nodes, points);

  const RunResult r = Cli({"eval", "--model", "street", "--data", DemoScene(2), "--json"});
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  const auto report = nlohmann::json::parse(r.out);
  EXPECT_EQ(report["model"]["kind"], "amn");
  EXPECT_GT(report["overall_accuracy"].get<double>(), 0.85);
  EXPECT_DOUBLE_EQ(report["reduction_ratio"].get<double>(), nodes / points);
  EXPECT_GT(report["seconds"]["train"].get<double>(), 0);
  EXPECT_GT(report["seconds"]["infer"].get<double>(), 0);

  for (const char* bad : {"c=0", "neighbours=0", "reduction=sometimes"}) {
    const RunResult rejected = Train("bad", train, /*wait=*/true, "amn", {bad});
    EXPECT_EQ(rejected.exit_code, 2) << bad << ": " << Describe(rejected);
    EXPECT_THAT(rejected.err, HasSubstr("INVALID_ARGUMENT"));
    const std::string key(bad, std::string(bad).find('='));
    EXPECT_THAT(rejected.err, HasSubstr(key)) << bad;
  }
}

TEST_F(CliServerTest, CompleteWritesMeshesTheCompletedSceneAndAReport) {
  const std::string scene = DemoScene(1);
  const std::string out = dir_ + "/completed";
  const RunResult r = Cli({"complete", "--label-map", LabelMapPath(), "--in", scene, "--out", out,
                           "--classes", "pole,facade"});
  ASSERT_EQ(r.exit_code, 0) << Describe(r) << server_->Log();
  std::ifstream file(out + "/report.json");
  const auto report = nlohmann::json::parse(file);
  std::map<std::string, int> entities;
  for (const auto& e : report["entities"]) {
    ++entities[e["class"].get<std::string>()];
    EXPECT_TRUE(std::filesystem::exists(out + "/" + e["mesh"].get<std::string>())) << e.dump();
  }
  EXPECT_GE(entities["pole"], 2);  // The demo street has several poles.
  EXPECT_GE(entities["facade"], 1);
  EXPECT_EQ(entities.size(), 2u);
  int pole_entities = 0;
  for (const auto& p : report["prototypes"]) {
    if (p["class"] == "pole") pole_entities += static_cast<int>(p["entities"].size());
  }
  EXPECT_EQ(pole_entities, entities["pole"]);
  auto completed = cloud::ReadPcd(out + "/completed.pcd");
  ASSERT_TRUE(completed.ok()) << completed.status();
  EXPECT_TRUE(completed->HasField("label"));
  EXPECT_TRUE(completed->HasField("entity"));

  const RunResult unknown = Cli({"complete", "--label-map", LabelMapPath(), "--in", scene, "--out",
                                 out, "--classes", "window"});
  EXPECT_EQ(unknown.exit_code, 2) << Describe(unknown);
  EXPECT_THAT(unknown.err, HasSubstr("INVALID_ARGUMENT"));
  EXPECT_THAT(unknown.err, HasSubstr("'window'"));
  const RunResult bad_option = Cli({"complete", "--label-map", LabelMapPath(), "--in", scene,
                                    "--out", out, "--option", "tolerance=-1"});
  EXPECT_EQ(bad_option.exit_code, 2) << Describe(bad_option);
  EXPECT_THAT(bad_option.err, HasSubstr("tolerance"));
  const RunResult neither = Cli({"complete", "--in", scene, "--out", out});
  EXPECT_EQ(neither.exit_code, 1) << Describe(neither);
  const RunResult no_model = Cli({"complete", "--model", "nosuch", "--in", scene, "--out", out});
  EXPECT_EQ(no_model.exit_code, 2) << Describe(no_model);
  EXPECT_THAT(no_model.err, HasSubstr("NOT_FOUND"));
}

TEST_F(CliServerTest, EvalCompletionScoresSubClassesAgainstTheCapturesTruth) {
  const std::string capture = dir_ + "/facade";
  const RunResult sim =
      Cli({"sim", "facade", "--sensor", "laser", "--seed", "11", "--out", capture});
  ASSERT_EQ(sim.exit_code, 0) << Describe(sim);
  const std::string map =
      (std::filesystem::path(LabelMapPath()).parent_path() / "sim_facade.txt").string();
  const RunResult r = Cli({"eval", "completion", "--label-map", map, "--data", capture, "--classes",
                           "window,wall", "--json"});
  ASSERT_EQ(r.exit_code, 0) << Describe(r) << server_->Log();
  const auto report = nlohmann::json::parse(r.out);
  EXPECT_EQ(report["class"], "window");
  EXPECT_GE(report["entities_scored"].get<int>(), 5);
  // With the true labels every window entity is one window, and its placed
  // prototype mesh lies in its box.
  EXPECT_GT(report["mean_purity"].get<double>(), 0.99);
  EXPECT_GT(report["mean_mesh_inside_box"].get<double>(), 0.5);
  const double ari = report["subclass_adjusted_rand"].get<double>();
  EXPECT_GE(ari, -1.0);
  EXPECT_LE(ari, 1.0);
  ASSERT_EQ(report["captures"].size(), 1u);

  const RunResult missing = Cli({"eval", "completion", "--label-map", map, "--data", dir_});
  EXPECT_NE(missing.exit_code, 0) << Describe(missing);
  const RunResult neither = Cli({"eval", "completion", "--data", capture});
  EXPECT_EQ(neither.exit_code, 1) << Describe(neither);
}

TEST_F(CliServerTest, RestartedServerListsTheModelAndLabelsTheSame) {
  TrainDemo();
  const std::string in = DemoScene(2);
  const RunResult before = Cli({"label", "--model", "demo", "--in", in, "--out", dir_ + "/a.pcd"});
  ASSERT_EQ(before.exit_code, 0) << Describe(before);

  ASSERT_TRUE(server_->Stop(15)) << server_->Log();
  StartServer();
  const RunResult list = Cli({"models", "list"});
  ASSERT_EQ(list.exit_code, 0) << Describe(list);
  EXPECT_THAT(list.out, HasSubstr("demo"));
  const RunResult after = Cli({"label", "--model", "demo:1", "--in", in, "--out", dir_ + "/b.pcd"});
  ASSERT_EQ(after.exit_code, 0) << Describe(after);
  EXPECT_EQ(Labels(dir_ + "/a.pcd"), Labels(dir_ + "/b.pcd"));
}

TEST_F(CliServerTest, KillDuringTrainingKeepsThePreviousVersionServing) {
  TrainDemo();
  const std::string in = DemoScene(2);
  const RunResult before = Cli({"label", "--model", "demo", "--in", in, "--out", dir_ + "/a.pcd"});
  ASSERT_EQ(before.exit_code, 0) << Describe(before);

  sim::DemoSceneOptions options;  // The full street: training runs for seconds.
  const std::string big = dir_ + "/big.pcd";
  ASSERT_TRUE(cloud::WritePcd(sim::MakeDemoStreet(options), big).ok());
  const RunResult started = Train("demo", big, /*wait=*/false);
  ASSERT_EQ(started.exit_code, 0) << Describe(started);
  const std::string id = started.out.substr(0, started.out.find('\n'));
  bool running = false;
  for (int i = 0; i < 200 && !running; ++i) {
    running = Cli({"jobs", "show", id}).out.find("RUNNING") != std::string::npos;
    if (!running) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(running) << server_->Log();
  server_.reset();  // SIGKILL, mid-training.

  StartServer();
  const RunResult show = Cli({"models", "show", "demo"});
  ASSERT_EQ(show.exit_code, 0) << Describe(show);
  EXPECT_THAT(show.out, HasSubstr("READY"));
  const RunResult second = Cli({"models", "show", "demo:2"});
  EXPECT_EQ(second.exit_code, 2) << Describe(second);
  EXPECT_THAT(second.err, HasSubstr("NOT_FOUND"));
  const RunResult job = Cli({"jobs", "show", id});
  ASSERT_EQ(job.exit_code, 0) << Describe(job);
  EXPECT_THAT(job.out, HasSubstr("FAILED"));
  EXPECT_THAT(job.out, HasSubstr("interrupted by server restart"));
  const RunResult after = Cli({"label", "--model", "demo", "--in", in, "--out", dir_ + "/b.pcd"});
  ASSERT_EQ(after.exit_code, 0) << Describe(after);
  EXPECT_EQ(Labels(dir_ + "/a.pcd"), Labels(dir_ + "/b.pcd"));
}

TEST_F(CliServerTest, CategorizeTakesSegmentationOverridesAndNamesBadOnes) {
  std::vector<std::string> train = {"train",
                                    "--kind",
                                    "bln",
                                    "--name",
                                    "table",
                                    "--label-map",
                                    SourceRoot() + "/data/label_maps/sim_tabletop.txt",
                                    "--param",
                                    "categories=box,plate,glass,mug,bottle,silverware",
                                    "--param",
                                    "min_cluster_points=20",
                                    "--wait",
                                    "--data"};
  for (int seed = 1; seed <= 5; ++seed) {
    const std::string out = dir_ + "/tt" + std::to_string(seed);
    const RunResult sim =
        Cli({"sim", "tabletop", "--sensor", "tof", "--seed", std::to_string(seed), "--out", out});
    ASSERT_EQ(sim.exit_code, 0) << Describe(sim);
    train.push_back(out + "/cloud.pcd");
  }
  const RunResult trained = Cli(train, 60);
  ASSERT_EQ(trained.exit_code, 0) << Describe(trained) << server_->Log();

  const std::string scene = dir_ + "/tt5/cloud.pcd";
  const RunResult up = Cli({"categorize", "--model", "table", "--in", scene, "--option", "up=0,0,1",
                            "--option", "flying_pixel_jump=0.05", "--json"});
  ASSERT_EQ(up.exit_code, 0) << Describe(up);
  const auto report = nlohmann::json::parse(up.out);
  EXPECT_GE(report["objects"].size(), 3u);
  for (const auto& object : report["objects"]) EXPECT_NE(object["category"], "table");

  const RunResult fixed =
      Cli({"categorize", "--model", "table", "--in", scene, "--option", "laplace=2"});
  EXPECT_EQ(fixed.exit_code, 2) << Describe(fixed);
  EXPECT_THAT(fixed.err, HasSubstr("INVALID_ARGUMENT: options: 'laplace' cannot be set per "
                                   "request"));
  const RunResult bad =
      Cli({"categorize", "--model", "table", "--in", scene, "--option", "plane_distance=-1"});
  EXPECT_EQ(bad.exit_code, 2) << Describe(bad);
  EXPECT_THAT(bad.err, HasSubstr("options: plane_distance: must be > 0"));
  const RunResult usage = Cli({"categorize", "--model", "table", "--in", scene, "--option", "up"});
  EXPECT_EQ(usage.exit_code, 1) << Describe(usage);
}

// A small cascade for the Kurt-like robot trained by perceptd from scans it
// simulates (no data sent; the model of tests/server/cascade_kind_test),
// then percept localize and percept eval localize on a held-out capture.
TEST_F(CliServerTest, CascadeTrainsFromSimulatedScansLocalizesAndEvaluates) {
  const RunResult trained =
      Cli({"train", "--kind", "cascade", "--name", "objects", "--param", "classes=kurt", "--param",
           "sim_scans=16", "--param", "stages=6", "--param", "features_per_stage=400", "--param",
           "max_trees_per_stage=30", "--param", "min_neighbors=1", "--wait"},
          120);
  ASSERT_EQ(trained.exit_code, 0) << Describe(trained) << server_->Log();

  const std::string capture = dir_ + "/loc3";
  const RunResult sim = Cli({"sim", "localization", "--seed", "3", "--out", capture});
  ASSERT_EQ(sim.exit_code, 0) << Describe(sim);
  std::ifstream truth_file(capture + "/ground_truth.json");
  const auto truth = nlohmann::json::parse(truth_file);
  std::vector<double> kurt;
  for (const auto& o : truth["objects"])
    if (o["label"] == 11) kurt = o["pose"]["translation"].get<std::vector<double>>();
  ASSERT_EQ(kurt.size(), 3u);

  const RunResult localized = Cli({"localize", "--model", "objects", "--in", capture + "/cloud.pcd",
                                   "--out", dir_ + "/detections.json"},
                                  60);
  ASSERT_EQ(localized.exit_code, 0) << Describe(localized);
  std::ifstream detections_file(dir_ + "/detections.json");
  const auto detections = nlohmann::json::parse(detections_file);
  double nearest = 1e9;
  for (const auto& d : detections["detections"]) {
    EXPECT_EQ(d["class"], "kurt");
    if (!d["localized"]) continue;
    const auto t = d["pose"]["translation"].get<std::vector<double>>();
    nearest = std::min(nearest, std::hypot(t[0] - kurt[0], t[1] - kurt[1], t[2] - kurt[2]));
    EXPECT_GT(d["d"].get<double>(), 0);
  }
  EXPECT_LT(nearest, 0.15) << localized.out;
  EXPECT_GT(detections["seconds"]["total"].get<double>(), 0);

  const RunResult eval =
      Cli({"eval", "localize", "--model", "objects", "--data", capture, "--json"}, 60);
  ASSERT_EQ(eval.exit_code, 0) << Describe(eval);
  const auto report = nlohmann::json::parse(eval.out);
  ASSERT_EQ(report["table"].size(), 1u);
  const auto& row = report["table"][0];
  EXPECT_EQ(row["class"], "kurt");
  EXPECT_EQ(report["images"], 4);
  EXPECT_GE(row["truth"].get<int>(), 1);
  EXPECT_GE(row["detection_rate"].get<double>(), 0.5) << eval.out;
  EXPECT_GE(row["localized_matched"].get<int>(), 1) << eval.out;
  EXPECT_TRUE(report.contains("d_correct") && report.contains("d_wrong"));

  // A scan without reflectance is refused by the server, naming the field.
  const std::string plain = DemoScene(1);
  const RunResult bad =
      Cli({"localize", "--model", "objects", "--in", plain, "--out", dir_ + "/x.json"});
  EXPECT_EQ(bad.exit_code, 2) << Describe(bad);
  EXPECT_THAT(bad.err, HasSubstr("INVALID_ARGUMENT: cloud: Localize needs a 'reflectance'"));
}

TEST_F(CliServerTest, FailuresPrintTheStatusAndUseDistinctExitCodes) {
  const std::string scene = DemoScene(1);
  const RunResult unknown =
      Cli({"label", "--model", "nosuch", "--in", scene, "--out", dir_ + "/o.pcd"});
  EXPECT_EQ(unknown.exit_code, 2) << Describe(unknown);
  EXPECT_THAT(unknown.err, HasSubstr("error: NOT_FOUND:"));

  const RunResult missing =
      Cli({"label", "--model", "demo", "--in", dir_ + "/none.pcd", "--out", dir_ + "/o.pcd"});
  EXPECT_EQ(missing.exit_code, 3) << Describe(missing);

  const RunResult kind = Cli({"train", "--kind", "nosuch", "--name", "x", "--data", scene});
  EXPECT_EQ(kind.exit_code, 1) << Describe(kind);
  EXPECT_THAT(kind.err, HasSubstr("known kinds: pointwise, amn"));
  EXPECT_EQ(Cli({}).exit_code, 1);
  EXPECT_EQ(Cli({"models", "show", "demo:zero"}).exit_code, 1);

  const RunResult bad_name =
      Cli({"train", "--kind", "POINTWISE", "--name", "../evil", "--data", scene, "--wait"});
  EXPECT_EQ(bad_name.exit_code, 2) << Describe(bad_name);
  EXPECT_THAT(bad_name.err, HasSubstr("INVALID_ARGUMENT"));

  ASSERT_TRUE(server_->Stop(15));
  const std::string address = server_->address();
  const RunResult down =
      testing::Run({BinaryRoot() + "/bin/percept", "--server", address, "health"}, 20, dir_);
  EXPECT_EQ(down.exit_code, 2) << Describe(down);
  EXPECT_THAT(down.err, HasSubstr("UNAVAILABLE"));
}

class CliLocalTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing::MakeTempDir("percept-local-"); }
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  RunResult Cli(std::vector<std::string> args) {
    args.insert(args.begin(), BinaryRoot() + "/bin/percept");
    return testing::Run(args, 30, dir_);
  }
  std::string dir_;
};

TEST_F(CliLocalTest, SimDemoIsDeterministicAndRawLabeled) {
  const RunResult a = Cli({"sim", "demo", "--seed", "7", "--out", dir_ + "/a.pcd"});
  const RunResult b = Cli({"sim", "demo", "--seed", "7", "--out", dir_ + "/b.pcd"});
  ASSERT_EQ(a.exit_code, 0) << Describe(a);
  ASSERT_EQ(b.exit_code, 0) << Describe(b);
  EXPECT_THAT(a.out, HasSubstr("synthetic demo street"));
  EXPECT_EQ(testing::ReadFile(dir_ + "/a.pcd"), testing::ReadFile(dir_ + "/b.pcd"));
  const std::vector<int32_t> labels = Labels(dir_ + "/a.pcd");
  EXPECT_EQ(std::set<int32_t>(labels.begin(), labels.end()),
            (std::set<int32_t>{1100, 1103, 1200, 1300, 1400}));
}

TEST_F(CliLocalTest, RenderDrawsByClassWithALabelMapAndByHeightWithout) {
  ASSERT_EQ(Cli({"sim", "demo", "--seed", "1", "--out", dir_ + "/s.pcd"}).exit_code, 0);
  const RunResult by_class = Cli(
      {"render", "--in", dir_ + "/s.pcd", "--out", dir_ + "/c.png", "--label-map", LabelMapPath()});
  ASSERT_EQ(by_class.exit_code, 0) << Describe(by_class);
  EXPECT_THAT(by_class.out, HasSubstr("by class"));
  EXPECT_FALSE(cv::imread(dir_ + "/c.png").empty());

  sim::DemoSceneOptions options;
  options.length = 10;
  ASSERT_TRUE(cloud::WritePcd(cloud::FromPoints(*cloud::ReadPoints(sim::MakeDemoStreet(options))),
                              dir_ + "/xyz.pcd")
                  .ok());
  const RunResult by_height = Cli({"render", "--in", dir_ + "/xyz.pcd", "--out", dir_ + "/h.png"});
  ASSERT_EQ(by_height.exit_code, 0) << Describe(by_height);
  EXPECT_THAT(by_height.out, HasSubstr("by height"));

  const RunResult missing = Cli({"render", "--in", dir_ + "/none.pcd", "--out", dir_ + "/x.png"});
  EXPECT_EQ(missing.exit_code, 3) << Describe(missing);
}

// percept eval kitchen on small simulated kitchens (2 units, coarse scans):
// Table IV's three CRFs, fixtures and hinges; a saved model scores the same
// test kitchen the same; bad options and files are named.
TEST_F(CliLocalTest, EvalKitchenPrintsTableIvFixturesAndHingesAndReusesASavedModel) {
  const std::vector<std::string> small = {"eval",        "kitchen", "--test",      "1",
                                          "--units",     "2",       "--fine-step", "0.6",
                                          "--wide-step", "0.9",     "--quiet"};
  std::vector<std::string> train = small;
  train.insert(train.end(), {"--train", "2", "--json", "--model-out", dir_ + "/kitchen.bin"});
  const RunResult trained = Cli(train);
  ASSERT_EQ(trained.exit_code, 0) << Describe(trained);
  const nlohmann::json j = nlohmann::json::parse(trained.out);
  for (const char* model : {"horizontal", "vertical", "furniture"}) {
    const auto& t = j.at(model);
    int64_t support = 0;
    for (const auto& [name, c] : t.at("per_class").items())
      support += c.at("support").get<int64_t>();
    EXPECT_EQ(support, t.at("items").get<int64_t>()) << model;
    EXPECT_GE(t.at("item_accuracy").get<double>(), 0) << model;
    EXPECT_LE(t.at("macro_precision").get<double>(), 1) << model;
  }
  EXPECT_EQ(j.at("horizontal").at("class_names"), nlohmann::json({"floor", "table", "ceiling"}));
  EXPECT_EQ(j.at("furniture").at("class_names"),
            nlohmann::json({"cupboard", "drawer", "appliance", "side"}));
  // The floor, the counter tops and the ceiling of a 2-unit kitchen.
  EXPECT_GE(j.at("horizontal").at("items").get<int>(), 3);
  EXPECT_GE(j.at("horizontal").at("item_accuracy").get<double>(), 0.6);
  EXPECT_GT(j.at("fixtures").at("truth").get<int>(), 0);
  EXPECT_GT(j.at("hinges").at("doors").get<int>(), 0);
  EXPECT_EQ(j.at("scans"), 1);
  EXPECT_EQ(j.at("training").at("scans"), 2);
  EXPECT_EQ(j.at("first_test_seed"), 1001);

  std::vector<std::string> reuse = small;
  reuse.insert(reuse.end(), {"--model-in", dir_ + "/kitchen.bin", "--json"});
  const RunResult again = Cli(reuse);
  ASSERT_EQ(again.exit_code, 0) << Describe(again);
  const nlohmann::json k = nlohmann::json::parse(again.out);
  for (const char* part : {"horizontal", "vertical", "furniture", "fixtures", "hinges"})
    EXPECT_EQ(k.at(part), j.at(part)) << part;

  std::vector<std::string> text = small;
  text.insert(text.end(), {"--model-in", dir_ + "/kitchen.bin"});
  const RunResult table = Cli(text);
  ASSERT_EQ(table.exit_code, 0) << Describe(table);
  for (const char* line :
       {"Table IV", "Horizontal planes", "Vertical planes", "Furniture candidates", "item accuracy",
        "macro", "Fixtures: precision", "Hinges:"})
    EXPECT_THAT(table.out, HasSubstr(line));

  EXPECT_EQ(Cli({"eval", "kitchen", "--train", "0"}).exit_code, 1);
  const RunResult overlap =
      Cli({"eval", "kitchen", "--first-train-seed", "1000", "--train", "3", "--quiet"});
  EXPECT_EQ(overlap.exit_code, 1) << Describe(overlap);
  EXPECT_THAT(overlap.err, HasSubstr("overlap"));
  const RunResult missing = Cli({"eval", "kitchen", "--model-in", dir_ + "/none.bin", "--quiet"});
  EXPECT_EQ(missing.exit_code, 3) << Describe(missing);
  EXPECT_THAT(missing.err, HasSubstr("none.bin"));
}

}  // namespace
}  // namespace percept
