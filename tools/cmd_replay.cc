// camnav replay --building B --phone-video V --phone-intrinsics K.json [--camera-video CAM_ID=V
// ...]
//   [--to DESTINATION] [--out track.jsonl] [--sensors sensors.jsonl] [--camera-start S]
// One whole navigation session offline through the session code of the daemon (core/nav), one
// JSON line per phone frame (docs/interfaces.md).
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>

#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "config/building_loader.h"
#include "config/nav_json.h"
#include "config/vocabulary_file.h"
#include "core/nav/session.h"
#include "media/camera_source.h"
#include "tools/commands.h"
#include "tools/image_checks.h"
#include "tools/locate_pipeline.h"

namespace camnav::tools {
namespace {

using nlohmann::json;

int Fail(int code, const std::string& error, const std::string& message) {
  return ReportFailure("replay", false, code, error, message);
}

// What the phone's sensors said with each frame (sensors.jsonl of camnav sim, or a recording
// of what a phone sent): by frame number.
struct SensorLine {
  std::optional<double> t;
  std::optional<Eigen::Vector3d> gravity;
  std::optional<Eigen::Vector4d> attitude;
  std::optional<double> steps;
};

std::optional<std::string> ReadSensors(const std::string& path,
                                       std::map<int64_t, SensorLine>& out) {
  std::ifstream in(path);
  if (!in) return "cannot read " + path;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path + ":" + std::to_string(line);
    const json j = json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) return where + ": not a JSON object";
    if (!j.contains("frame") || !j["frame"].is_number_integer()) {
      return where + ": \"frame\" must be an integer";
    }
    SensorLine s;
    if (j.contains("t")) {
      if (!j["t"].is_number()) return where + ": \"t\" must be a number (seconds)";
      s.t = j["t"].get<double>();
    }
    PhoneFrame read;
    if (const auto bad = config::ReadPhoneSensors(j, read)) {
      return where + ": " + bad->field + ": " + bad->message;
    }
    s.gravity = read.gravity_in_phone;
    s.attitude = read.attitude;
    s.steps = read.steps;
    out[j["frame"].get<int64_t>()] = s;
  }
  return std::nullopt;
}

// One camera's footage, read forward in step with the phone's clock; its features prepared
// once per camera frame, as the daemon caches them.
struct CameraFeed {
  size_t camera = 0;
  std::string what;
  std::unique_ptr<cv::VideoCapture> capture;  // none for a still image
  double fps = 2.0;
  int64_t index = -1;   // of the frame `current` holds
  bool warned = false;  // about frames of the wrong size
  std::shared_ptr<const CameraFrameFeatures> current;
};

}  // namespace

int RunReplay(const ReplayArgs& a, std::ostream& log) {
  const auto method = ParseLocateMethod(a.method);
  if (!method) {
    return Fail(kBadInput, "BAD_OPTION", "--method " + a.method + " is not available");
  }
  if (!(a.fps > 0 && a.fps <= 1000)) return Fail(kBadInput, "BAD_OPTION", "--fps must be > 0");
  if (!(a.camera_start_s >= 0)) {
    return Fail(kBadInput, "BAD_OPTION", "--camera-start must be >= 0 seconds");
  }
  SessionOptions options;
  options.method = *method;
  options.route.accessible = a.accessible;
  options.use_steps = a.steps;
  std::string vocabulary_error;
  options.locate.vocabulary = config::LoadVocabularyOption(a.vocabulary, vocabulary_error);
  if (!vocabulary_error.empty()) {
    return Fail(kBadInput, "BAD_OPTION", "--vocabulary: " + vocabulary_error);
  }
  const auto loaded = config::LoadBuildingFile(a.building);
  if (!loaded.ok()) {
    std::string message;
    for (const auto& e : loaded.errors) message += (message.empty() ? "" : "; ") + e.ToString();
    return Fail(kBadInput, "BAD_BUILDING", a.building + ": " + message);
  }
  const std::shared_ptr<const Building> b = loaded.building;
  std::vector<config::Problem> problems;
  const auto k = config::LoadIntrinsicsFile(a.phone_intrinsics, problems);
  if (!k) {
    return Fail(kBadInput, "BAD_INTRINSICS",
                "--phone-intrinsics: " + (problems.empty() ? "" : problems[0].ToString()));
  }
  std::map<int64_t, SensorLine> sensors;
  if (!a.sensors.empty()) {
    if (const auto bad = ReadSensors(a.sensors, sensors)) {
      return Fail(kBadInput, "BAD_SENSORS", "--sensors: " + *bad);
    }
  }
  cv::VideoCapture phone;
  if (const auto bad = media::OpenVideo(a.phone_video, phone)) {
    return Fail(kBadInput, "BAD_VIDEO", "--phone-video: " + *bad);
  }

  // The cameras: the given videos, or each camera's own source.
  std::vector<CameraFeed> feeds;
  auto add_feed = [&](size_t cam, const std::string& source) -> std::optional<std::string> {
    CameraFeed f;
    f.camera = cam;
    f.what = "camera " + b->cameras()[cam].id;
    f.fps = b->cameras()[cam].fps;
    if (media::IsStillImage(source)) {
      const cv::Mat still = media::ReadStill(source);
      if (still.empty()) return "cannot read its image";
      if (auto bad = SizeMismatch(still, b->cameras()[cam].intrinsics, f.what + "'s frame")) {
        return bad;
      }
      f.current = std::make_shared<const CameraFrameFeatures>(
          PrepareCameraFrame(*b, cam, still, options.locate, {*method}));
      f.index = 0;
    } else {
      f.capture = std::make_unique<cv::VideoCapture>();
      if (auto bad = media::OpenSource(source, *f.capture)) return bad;
      f.fps = media::VideoFps(*f.capture, f.fps);
    }
    feeds.push_back(std::move(f));
    return std::nullopt;
  };
  for (const std::string& spec : a.camera_videos) {
    const size_t eq = spec.find('=');
    if (eq == std::string::npos) {
      return Fail(kBadInput, "BAD_OPTION", "--camera-video must be CAM_ID=VIDEO: " + spec);
    }
    const auto cam = b->FindCamera(spec.substr(0, eq));
    if (!cam) {
      return Fail(kBadInput, "UNKNOWN_CAMERA",
                  "--camera-video: no camera \"" + spec.substr(0, eq) + "\" in the building");
    }
    const std::string path = spec.substr(eq + 1);
    if (auto bad = add_feed(*cam, "file:" + path)) {
      return Fail(kBadInput, "BAD_VIDEO", "--camera-video " + spec + ": " + *bad);
    }
  }
  if (a.camera_videos.empty()) {
    for (size_t c = 0; c < b->cameras().size(); ++c) {
      if (auto bad = add_feed(c, b->cameras()[c].source)) {
        log << "camnav replay: camera " << b->cameras()[c].id << " ("
            << b->cameras()[c].source_redacted << "): " << *bad << "; going on without it\n";
      }
    }
  }

  Session session(b, std::make_shared<const RouteGraph>(*b), *k, options);
  if (!a.to.empty()) {
    if (const auto bad = session.SetDestination(a.to)) {
      return Fail(kBadInput, "UNKNOWN_DESTINATION", "--to: " + *bad);
    }
  }
  std::ofstream file;
  if (!a.out.empty()) {
    file.open(a.out);
    if (!file) return Fail(kBadInput, "BAD_OPTION", "--out: cannot write " + a.out);
  }
  std::ostream& out = a.out.empty() ? std::cout : file;

  std::map<std::string, int> states;
  std::vector<double> track_ms, upkeep_ms;
  int fixes = 0;
  std::optional<int64_t> arrived_at;
  cv::Mat image;
  for (int64_t i = 0; phone.read(image); ++i) {
    if (i == 0) {
      if (const auto bad = SizeMismatch(image, *k, "--phone-video's frames")) {
        return Fail(kBadInput, "SIZE_MISMATCH", *bad);
      }
    }
    PhoneFrame frame;
    frame.image = image;
    frame.t_s = static_cast<double>(i) / a.fps;
    if (const auto it = sensors.find(i); it != sensors.end()) {
      if (it->second.t) frame.t_s = *it->second.t;
      frame.gravity_in_phone = it->second.gravity;
      if (a.attitude) frame.attitude = it->second.attitude;
      frame.steps = it->second.steps;
    }
    // Each camera's frame at the same moment.
    FrameRefs cameras;
    for (CameraFeed& f : feeds) {
      if (f.capture) {
        const auto want =
            static_cast<int64_t>(std::floor((a.camera_start_s + frame.t_s) * f.fps + 1e-9));
        cv::Mat cam_image;
        bool read = false;
        while (f.index < want && f.capture->read(cam_image)) {
          ++f.index;
          read = true;
        }
        if (read && f.index == want) {
          const auto bad = SizeMismatch(cam_image, b->cameras()[f.camera].intrinsics, f.what);
          if (!bad) {
            f.current = std::make_shared<const CameraFrameFeatures>(
                PrepareCameraFrame(*b, f.camera, cam_image, options.locate, {*method}));
          } else {
            f.current.reset();
            if (!f.warned) log << "camnav replay: " << *bad << "; its frames are skipped\n";
            f.warned = true;
          }
        }
      }
      if (f.current) cameras.push_back(f.current.get());
    }
    const NavUpdate u = session.Process(frame, cameras);
    out << config::NavUpdateJson(*b, u).dump() << "\n";
    if (u.source == "vo" || u.source == "relocalized") track_ms.push_back(u.track_ms);
    const MaintenanceStats upkeep = session.Maintain();
    if (upkeep.ms > 0) upkeep_ms.push_back(upkeep.ms);
    ++states[NavStateName(u.state)];
    if (u.fix && u.fix->ok) ++fixes;
    if (u.state == NavState::kArrived && !arrived_at) arrived_at = i;
    if ((i + 1) % 50 == 0) log << "replay: " << i + 1 << " frames\n";
  }
  if (session.frames() == 0) {
    return Fail(kBadInput, "BAD_VIDEO", "--phone-video: no frame could be read");
  }
  log << "replay: " << session.frames() << " frames, " << fixes << " fixes;";
  for (const auto& [state, n] : states) log << " " << state << " " << n;
  if (!a.to.empty()) {
    log << (arrived_at ? "; arrived at frame " + std::to_string(*arrived_at)
                       : std::string("; not arrived"));
  }
  log << "\n";
  // The odometry's time (one thread): per frame it placed, and the map upkeep after the frames
  // that had some.
  log << std::fixed << std::setprecision(1) << "replay: odometry ";
  if (track_ms.empty()) {
    log << "placed no frame by itself";
  } else {
    log << Percentile(track_ms, 0.5) << " ms median per frame it placed (p90 "
        << Percentile(track_ms, 0.9) << ")";
  }
  log << "; map upkeep after " << upkeep_ms.size() << " frames";
  if (!upkeep_ms.empty()) log << ", " << Percentile(upkeep_ms, 0.5) << " ms median";
  log << "\n";
  // The semantic map: points per area.
  const SemanticMap& semantic = session.semantic_map();
  log << "replay: semantic map " << semantic.points().size() << " points";
  for (size_t f = 0; f < b->floors().size(); ++f) {
    for (const AreaCount& c : semantic.Counts(f)) {
      log << ", " << (c.area ? b->areas()[*c.area].id : std::string("(no area)")) << " "
          << c.points;
    }
  }
  log << "\n";
  if (!a.semantic_out.empty()) {
    std::ofstream sem(a.semantic_out);
    sem << config::SemanticMapJson(*b, semantic).dump() << "\n";
    if (!sem.good()) return Fail(kInternalError, "WRITE_FAILED", "cannot write --semantic-out");
  }
  return out.good() ? kOk : Fail(kInternalError, "WRITE_FAILED", "cannot write the track");
}

void AddReplayCommand(CLI::App& app, CommandContext& context) {
  auto a = std::make_shared<ReplayArgs>();
  auto* cmd = app.add_subcommand("replay", "Run one navigation session offline, frame by frame");
  cmd->add_option("--building", a->building, "Building file")->required();
  cmd->add_option("--phone-video", a->phone_video,
                  "The phone's video, or an image sequence such as walk/%05d.jpg")
      ->required();
  cmd->add_option("--phone-intrinsics", a->phone_intrinsics, "Its intrinsics (JSON)")->required();
  cmd->add_option("--camera-video", a->camera_videos,
                  "CAM_ID=VIDEO, a camera's footage over the same time (default: its source)");
  cmd->add_option(
      "--sensors", a->sensors,
      "JSON lines {frame, t, gravity, attitude, steps} with each phone frame (camnav sim writes "
      "them)");
  cmd->add_option("--to", a->to, "Destination: landmark id, area id or name");
  cmd->add_flag("--accessible", a->accessible, "Step-free routes only");
  cmd->add_flag("!--no-attitude", a->attitude,
                "Withhold the sensors file's attitude readings (a phone without a gyroscope)");
  cmd->add_flag("--steps,!--no-steps", a->steps,
                "Dead-reckon the sensors file's steps with the attitude (the default; "
                "--no-steps withholds them)");
  cmd->add_option("--out", a->out, "Write the JSON lines here (default: stdout)");
  cmd->add_option("--fps", a->fps, "The phone video's rate when --sensors gives no times")
      ->capture_default_str();
  cmd->add_option("--camera-start", a->camera_start_s,
                  "Seconds into the camera videos at which the phone video starts")
      ->capture_default_str();
  cmd->add_option("--method", a->method, "anchor, isat or auto")->capture_default_str();
  cmd->add_option("--vocabulary", a->vocabulary,
                  "Vocabulary file for camera selection (default: the shipped one; none: off)");
  cmd->add_option("--semantic-out", a->semantic_out,
                  "Write the session's semantic map (labelled map points) here, as JSON");
  cmd->callback([&context, a] { context.exit_code = RunReplay(*a, std::cerr); });
}

}  // namespace camnav::tools
