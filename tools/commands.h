// The subcommands of `camnav`; each adds itself to the CLI and sets the exit code it ends with.
#pragma once

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace camnav::tools {

// Exit codes of docs/interfaces.md.
enum ExitCode : int { kOk = 0, kInternalError = 1, kBadInput = 2, kCannotDo = 3 };

struct CommandContext {
  int exit_code = kOk;
};

// Bumped whenever camnav sim's images or truth change, so that camnav eval renders cached
// scenarios again (it is written to each rendering's manifest).
constexpr int kRendererVersion = 5;
// Bumped whenever only the simulated sensor readings change (2: the pedometer's steps): camnav
// eval then writes a cached rendering's sensors.jsonl again, not its images. A manifest without
// it is of version 1.
constexpr int kSensorsVersion = 2;

// Renders a scenario into `out` (camnav sim); also what camnav eval renders with. The summary
// line goes to `report`. `sensors_only`: into a rendering of the same scenario and seed there,
// only the phone's sensor readings again.
int RunSim(const std::string& scenario_path, const std::string& out, std::optional<uint64_t> seed,
           int jobs, std::ostream& report, bool sensors_only = false);

// Prints a failure as {"ok": false, "error": {code, message}} (with --json) or a line on stderr,
// and returns `exit_code`.
int ReportFailure(const char* command, bool as_json, int exit_code, const std::string& error_code,
                  const std::string& message);

// The p-quantile (0..1) of `values`, linearly interpolated; NaN when there are none.
double Percentile(std::vector<double> values, double p);

// camnav replay's options (docs/interfaces.md); also what camnav eval replays walks with.
struct ReplayArgs {
  std::string building;
  std::string phone_video;
  std::string phone_intrinsics;
  std::vector<std::string> camera_videos;  // CAM_ID=VIDEO
  std::string sensors;
  std::string to;
  std::string out;
  std::string method = "auto";
  std::string vocabulary;
  std::string semantic_out;
  double fps = 10.0;
  double camera_start_s = 0.0;
  bool accessible = false;
  bool attitude = true;  // give the session the sensors file's attitude readings
  bool steps = true;     // dead-reckon the phone's steps (SessionOptions::use_steps)
};

// One navigation session offline; failures are reported on stderr (ReportFailure), the
// summary lines go to `log`.
int RunReplay(const ReplayArgs& args, std::ostream& log);

void AddCheckCommand(CLI::App& app, CommandContext& context);
void AddFloorplanCommand(CLI::App& app, CommandContext& context);
void AddSimCommand(CLI::App& app, CommandContext& context);
void AddViewsCommand(CLI::App& app, CommandContext& context);
void AddRelposeCommand(CLI::App& app, CommandContext& context);
void AddLocateCommand(CLI::App& app, CommandContext& context);
void AddEvalCommand(CLI::App& app, CommandContext& context);
void AddVocabularyCommand(CLI::App& app, CommandContext& context);
void AddRouteCommand(CLI::App& app, CommandContext& context);
void AddReplayCommand(CLI::App& app, CommandContext& context);

}  // namespace camnav::tools
