// The subcommands of `percept`. Each Add*Command registers its subcommand
// (options, help) on the root app; when the command line selects it, the
// parse callback stores in `action` the function that runs it and returns the
// exit code (see rpc.h). main() parses, then runs the stored action.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

#include "clients/cli/rpc.h"

namespace percept::cli {

using Action = std::function<int()>;

// Server commands; `globals` is read when the action runs, after parsing.
void AddHealthCommand(CLI::App& app, const Globals& globals, Action& action);
void AddModelsCommand(CLI::App& app, const Globals& globals, Action& action);
void AddTrainCommand(CLI::App& app, const Globals& globals, Action& action);
void AddJobsCommand(CLI::App& app, const Globals& globals, Action& action);
void AddLabelCommand(CLI::App& app, const Globals& globals, Action& action);
void AddEvalCommand(CLI::App& app, const Globals& globals, Action& action);
void AddCompleteCommand(CLI::App& app, const Globals& globals, Action& action);
// `percept eval completion` under the eval command (complete_command.cc).
void AddEvalCompletionCommand(CLI::App& eval, const Globals& globals, Action& action);
// percept categorize, and `percept eval tabletop` under the eval command
// (categorize_command.cc).
void AddCategorizeCommand(CLI::App& app, const Globals& globals, Action& action);
void AddEvalTabletopCommand(CLI::App& eval, const Globals& globals, Action& action);
// percept localize, and `percept eval localize` under the eval command
// (localize_command.cc).
void AddLocalizeCommand(CLI::App& app, const Globals& globals, Action& action);
void AddEvalLocalizeCommand(CLI::App& eval, const Globals& globals, Action& action);
// percept map: a kitchen semantic map to JSON, SDF and PLY (map_command.cc).
void AddMapCommand(CLI::App& app, const Globals& globals, Action& action);

// Local tools: no server involved. `percept eval rgbd` (rgbd_command.cc).
void AddEvalRgbdCommand(CLI::App& eval, Action& action);
// `percept eval kitchen` (kitchen_command.cc).
void AddEvalKitchenCommand(CLI::App& eval, Action& action);
void AddRenderCommand(CLI::App& app, Action& action);
void AddSimCommand(CLI::App& app, Action& action);

}  // namespace percept::cli
