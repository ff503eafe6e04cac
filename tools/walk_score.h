// The scorer of navigation sessions on rendered walks (camnav eval): a session's updates (camnav
// replay's JSON lines) and its semantic map against the walk's ground truth, which only this
// scorer reads. The measures are iSAT's (docs/scenario-format.md, "Scoring a walk").
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/building/building.h"
#include "core/geometry/camera.h"
#include "core/route/route.h"

namespace camnav::tools {

struct WalkScoreOptions {
  double arrive_m = 2.0;          // "arrived" on a frame truly this close to the destination counts
  double false_arrive_m = 3.0;    // "arrived" truly farther than this is a false arrival
  double min_drift_walk_m = 1.0;  // drift is measured over stretches at least this long
  double checkpoint_m = 3.0;      // a turn's checkpoint: the first frame this close to it
  double false_fix_m = 2.0;       // a fix (the localization's own position) farther off is false
};

struct TurnCheckpoint {
  std::string landmark, expected;  // the turn's landmark and action
  int frame = 0;
  std::string shown, shown_at;  // the instruction shown on that frame
  bool right = false;
};

struct WalkScore {
  int frames = 0;
  double length_m = 0.0;
  int placed = 0;  // frames with a position (tracking or arrived)
  bool arrived = false;
  std::optional<int> arrived_at;  // the first right arrival's frame
  int arrived_while_far = 0;
  std::vector<double> errors_m;   // per placed frame, on the floor
  std::vector<double> drift_pct;  // per odometry frame: error gained since the last fix / walked
  std::vector<TurnCheckpoint> checkpoints;
  int fix_attempts = 0;              // frames localized against the cameras (a fix tried)
  std::vector<double> fix_errors_m;  // per fix given, its own position's error on the floor
  int false_fixes = 0;               // of those, the ones more than false_fix_m off
};

// `truth` and `track` are the walk's truth lines and the session's update lines, frame by frame.
// `reference` is the route from the walk's true start whose turns are the checkpoints (none
// skips them).
WalkScore ScoreWalk(const Building& building, const std::vector<nlohmann::json>& truth,
                    const std::vector<nlohmann::json>& track, const Route* reference,
                    const WalkScoreOptions& options = {});

// The landmark nearest to the walk's true start, on its floor: where the reference route starts.
std::optional<size_t> NearestLandmark(const Building& building, const nlohmann::json& truth0);

struct SemanticScore {
  int points = 0;  // points whose true surface point was found
  int right = 0;
  std::optional<double> accuracy;
  std::optional<double> position_error_median_m;
  // Of `points`, those made from a pixel on a person (or within 2 px of one) in the rendering's
  // people mask: a passer-by, not the building. Unset when the rendering has no masks.
  std::optional<int> on_people;
  int right_on_people = 0;  // of `on_people`, those labelled with the true area
  // True area -> labelled area -> points ("-" for no area).
  std::map<std::string, std::map<std::string, int>> confusion;
};

// Each map point's true position is where the ray through the pixel it was made from, cast from
// the phone's true pose at that moment, first meets the building (floor, ceiling, walls, POI
// boards) or, where the people mask shows a person at that pixel and the truth line says where
// they stood (`people`), that person's cut-outs; its true label is the area there, 1 cm on the
// camera's side. With `render_dir`, the truth lines' people masks (paths relative to it) are
// read for that and to count the points on people (left unset when a mask cannot be read as
// 16-bit labels).
SemanticScore ScoreSemantic(const Building& building, const Intrinsics& phone,
                            const std::vector<nlohmann::json>& truth,
                            const nlohmann::json& semantic_map,
                            const std::filesystem::path& render_dir = {});

// JSON lines of a file (blank lines skipped); an error names the file and line.
std::optional<std::string> ReadJsonLines(const std::string& path, std::vector<nlohmann::json>& out);

}  // namespace camnav::tools
