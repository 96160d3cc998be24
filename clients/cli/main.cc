// percept: the command-line client of perceptd and its local tools.
#include <cstdio>

#include <CLI/CLI.hpp>

#include "clients/cli/commands.h"

int main(int argc, char** argv) {
  using namespace percept::cli;
  CLI::App app{
      "percept: the client of the percept perception service (perceptd) and its local tools.\n"
      "Server commands talk to --server (default 127.0.0.1:50051, or env PERCEPT_SERVER).\n"
      "Exit codes: 0 ok, 1 usage error, 2 server/RPC error (gRPC code printed), 3 local file "
      "error.",
      "percept"};
  app.footer(
      "Commands (each has --help):\n"
      "  percept [--server ADDR] health\n"
      "  percept [--server ADDR] models list|show NAME|delete NAME|export NAME FILE|import FILE "
      "[--name NAME] [--json]\n"
      "  percept [--server ADDR] train --kind KIND --name NAME --data FILE... [--label-map FILE] "
      "[--param KEY=VALUE]... [--validation-fraction F] [--server-side] [--wait]\n"
      "  percept [--server ADDR] jobs list | show ID | cancel ID | watch ID\n"
      "  percept [--server ADDR] label --model NAME[:VERSION] --in FILE --out FILE [--png FILE]\n"
      "  percept [--server ADDR] eval --model NAME[:VERSION] --data FILE... [--label-map FILE] "
      "[--json]\n"
      "  percept [--server ADDR] complete (--model NAME[:VERSION] | --label-map FILE) --in FILE "
      "--out DIR [--classes A,B] [--option KEY=VALUE]...\n"
      "  percept [--server ADDR] categorize --model NAME[:VERSION] --in FILE [--json]\n"
      "  percept [--server ADDR] eval tabletop --model NAME[:VERSION] --data FILE... "
      "[--label-map FILE] [--json]\n"
      "  percept [--server ADDR] localize --model NAME[:VERSION] --in SCAN --out FILE.json "
      "[--classes A,B] [--option KEY=VALUE]...\n"
      "  percept [--server ADDR] eval localize --model NAME[:VERSION] --data CAPTURE... "
      "[--json]\n"
      "  percept eval kitchen [--train N] [--test M] [--model-in FILE] [--json]\n"
      "  percept render --in FILE --out FILE.png [--label-map FILE]\n"
      "  percept sim demo --seed N --out FILE.pcd");
  app.require_subcommand(1);
  Globals globals;
  app.add_option("--server", globals.server, "perceptd address HOST:PORT")
      ->envname("PERCEPT_SERVER")
      ->capture_default_str();

  Action action;
  AddHealthCommand(app, globals, action);
  AddModelsCommand(app, globals, action);
  AddTrainCommand(app, globals, action);
  AddJobsCommand(app, globals, action);
  AddLabelCommand(app, globals, action);
  AddMapCommand(app, globals, action);
  AddEvalCommand(app, globals, action);
  AddCompleteCommand(app, globals, action);
  AddCategorizeCommand(app, globals, action);
  AddLocalizeCommand(app, globals, action);
  AddRenderCommand(app, action);
  AddSimCommand(app, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kOk : kUsage;
  }
  return action ? action() : UsageError("no command given; see percept --help");
}
