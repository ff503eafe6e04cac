// The subcommands of `camnav`; each adds itself to the CLI and sets the exit code it ends with.
#pragma once

#include <CLI/CLI.hpp>

namespace camnav::tools {

// Exit codes of docs/interfaces.md.
enum ExitCode : int { kOk = 0, kInternalError = 1, kBadInput = 2, kCannotDo = 3 };

struct CommandContext {
  int exit_code = kOk;
};

void AddCheckCommand(CLI::App& app, CommandContext& context);
void AddFloorplanCommand(CLI::App& app, CommandContext& context);
void AddSimCommand(CLI::App& app, CommandContext& context);
void AddViewsCommand(CLI::App& app, CommandContext& context);
void AddRelposeCommand(CLI::App& app, CommandContext& context);

}  // namespace camnav::tools
