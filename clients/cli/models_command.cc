// percept health, percept models ...
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>

#include "absl/strings/str_cat.h"
#include "clients/cli/commands.h"
#include "clients/cli/output.h"

namespace percept::cli {
namespace {

constexpr size_t kChunkBytes = 1 << 20;

int Health(const Globals& globals) {
  auto channel = OpenChannel(globals.server);
  int code = kOk;
  for (const std::string service : {"", "percept.v1.Perception"}) {
    std::string serving;
    const grpc::Status status = CheckHealth(channel, service, &serving);
    if (!status.ok()) return Fail(status);
    std::printf("%-22s %s\n", service.empty() ? "server" : service.c_str(), serving.c_str());
    if (serving != "SERVING") code = kRpcError;
  }
  std::printf("address                %s\n", globals.server.c_str());
  return code;
}

struct ModelsOptions {
  std::string model;
  std::string file;
  std::string name;
  bool all_versions = false;
  bool json = false;
};

int List(const Globals& globals, const ModelsOptions& o) {
  auto stub = Connect(globals.server);
  grpc::ClientContext context;
  SetDeadline(context, kControlDeadline);
  v1::ListModelsRequest request;
  request.set_all_versions(o.all_versions);
  v1::ListModelsResponse response;
  const grpc::Status status = stub->ListModels(&context, request, &response);
  if (!status.ok()) return Fail(status);
  if (o.json) {
    std::cout << ToJson(response);
  } else {
    std::cout << ModelTable({response.models().begin(), response.models().end()});
  }
  return kOk;
}

int Show(const Globals& globals, const ModelsOptions& o) {
  auto ref = ParseModelRef(o.model);
  if (!ref.ok()) return UsageError(ref.status().message());
  auto stub = Connect(globals.server);
  grpc::ClientContext context;
  SetDeadline(context, kControlDeadline);
  v1::ModelInfo info;
  const grpc::Status status = stub->GetModel(&context, *ref, &info);
  if (!status.ok()) return Fail(status);
  std::cout << (o.json ? ToJson(info) : ModelDetails(info));
  return kOk;
}

int Delete(const Globals& globals, const ModelsOptions& o) {
  auto ref = ParseModelRef(o.model);
  if (!ref.ok()) return UsageError(ref.status().message());
  auto stub = Connect(globals.server);
  grpc::ClientContext context;
  SetDeadline(context, kControlDeadline);
  v1::DeleteModelRequest request;
  *request.mutable_model() = *ref;
  v1::DeleteModelResponse response;
  const grpc::Status status = stub->DeleteModel(&context, request, &response);
  if (!status.ok()) return Fail(status);
  if (o.json) {
    std::cout << ToJson(response);
    return kOk;
  }
  for (uint64_t v : response.deleted_versions()) {
    std::printf("deleted %s:%llu\n", ref->name().c_str(), static_cast<unsigned long long>(v));
  }
  return kOk;
}

int Export(const Globals& globals, const ModelsOptions& o) {
  auto ref = ParseModelRef(o.model);
  if (!ref.ok()) return UsageError(ref.status().message());
  auto stub = Connect(globals.server);
  std::string bytes;
  const grpc::Status status = DownloadModel(*stub, *ref, &bytes);
  if (!status.ok()) return Fail(status);
  std::ofstream out(o.file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return Fail(absl::InternalError(absl::StrCat("cannot write ", o.file)));
  std::printf("exported %s (%zu bytes) to %s\n", FormatModelRef(*ref).c_str(), bytes.size(),
              o.file.c_str());
  return kOk;
}

int Import(const Globals& globals, const ModelsOptions& o) {
  std::ifstream in(o.file, std::ios::binary);
  if (!in) return Fail(absl::NotFoundError(absl::StrCat("cannot read ", o.file)));
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string name = o.name;
  if (name.empty()) {
    v1::Model model;
    if (!model.ParseFromString(bytes)) {
      return Fail(absl::InvalidArgumentError(
          absl::StrCat(o.file, " is not an exported model; give --name to let the server judge")));
    }
    name = model.info().name();
  }
  auto stub = Connect(globals.server);
  grpc::ClientContext context;
  SetDeadline(context, kWorkDeadline);
  v1::ModelInfo info;
  auto writer = stub->ImportModel(&context, &info);
  v1::ModelChunk chunk;
  chunk.mutable_info()->set_name(name);
  size_t offset = 0;
  do {
    chunk.set_data(bytes.substr(offset, kChunkBytes));
    offset += kChunkBytes;
    if (!writer->Write(chunk)) break;
    chunk.clear_info();
  } while (offset < bytes.size());
  writer->WritesDone();
  const grpc::Status status = writer->Finish();
  if (!status.ok()) return Fail(status);
  if (o.json) {
    std::cout << ToJson(info);
  } else {
    std::printf("imported %s as %s:%llu\n", o.file.c_str(), info.name().c_str(),
                static_cast<unsigned long long>(info.version()));
  }
  return kOk;
}

using Runner = int (*)(const Globals&, const ModelsOptions&);

CLI::App* Leaf(CLI::App& models, const char* name, const char* help, Runner run,
               const Globals& globals, std::shared_ptr<ModelsOptions> o, Action& action) {
  CLI::App* sub = models.add_subcommand(name, help);
  sub->callback(
      [&globals, o, run, &action] { action = [&globals, o, run] { return run(globals, *o); }; });
  return sub;
}

}  // namespace

void AddHealthCommand(CLI::App& app, const Globals& globals, Action& action) {
  app.add_subcommand("health", "Check that the server is SERVING")
      ->footer(
          "Asks grpc.health.v1 for the whole server and for percept.v1.Perception; exits 2 "
          "unless both are SERVING.")
      ->callback([&globals, &action] { action = [&globals] { return Health(globals); }; });
}

void AddModelsCommand(CLI::App& app, const Globals& globals, Action& action) {
  CLI::App* models =
      app.add_subcommand("models", "List, inspect, delete, export and import stored models");
  models->require_subcommand(1);
  auto o = std::make_shared<ModelsOptions>();
  const char* json_help = "Print JSON (proto3 mapping) instead of a table";

  CLI::App* list =
      Leaf(*models, "list", "List the latest version of every model", List, globals, o, action);
  list->add_flag("--all-versions", o->all_versions, "List every stored version");
  list->add_flag("--json", o->json, json_help);

  CLI::App* show = Leaf(*models, "show", "Show one model version: kind, classes, metrics, state",
                        Show, globals, o, action);
  show->add_option("NAME", o->model, "NAME or NAME:VERSION (default the latest)")->required();
  show->add_flag("--json", o->json, json_help);

  CLI::App* del = Leaf(*models, "delete", "Delete NAME (every version) or NAME:VERSION", Delete,
                       globals, o, action);
  del->add_option("NAME", o->model, "NAME or NAME:VERSION")->required();
  del->add_flag("--json", o->json, json_help);

  CLI::App* exp =
      Leaf(*models, "export", "Write a stored model to FILE (a serialized percept.v1.Model)",
           Export, globals, o, action);
  exp->add_option("NAME", o->model, "NAME or NAME:VERSION")->required();
  exp->add_option("FILE", o->file, "Output file")->required();

  CLI::App* imp = Leaf(*models, "import", "Store an exported model FILE as a new version", Import,
                       globals, o, action);
  imp->add_option("FILE", o->file, "A file written by `percept models export`")->required();
  imp->add_option("--name", o->name, "Store under this name (default the exported model's name)");
  imp->add_flag("--json", o->json, json_help);
}

}  // namespace percept::cli
