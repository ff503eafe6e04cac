// camnav eval --scenario S.scenario.json | --suite DIR [--method M ...] [--json]: renders the
// scenarios (cached), runs the localization on every single-pose frame through the same code as
// `camnav locate`, and scores it against the ground truth, which only this scorer reads.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <utility>

#include <fcntl.h>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sys/file.h>
#include <unistd.h>

#include "config/building_loader.h"
#include "config/scenario.h"
#include "config/vocabulary_file.h"
#include "tools/commands.h"
#include "tools/locate_pipeline.h"
#include "tools/walk_score.h"

namespace camnav::tools {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A frame counts as showing a POI (and so should get a fix) when at least this many of its
// pixels see a POI that some camera has a view of: about 20 x 20 pixels.
constexpr int kMinPoiPixels = 400;

struct EvalArgs {
  std::string scenario, work, features = "brisk";
  std::vector<std::string> suites;
  std::string vocabulary;
  int max_cameras = LocateOptions().max_cameras;
  std::vector<double> poi_tilts;
  std::vector<std::string> methods{"auto"};
  std::optional<uint64_t> seed;
  bool json = false;
  bool gravity = true;   // give the pipeline the phone's simulated gravity readings
  bool attitude = true;  // give the walks' sessions the simulated attitude readings
  bool steps = true;     // and dead-reckon their simulated steps
  bool align = true;     // LocateOptions::align_poi
  int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
};

struct Attempt {
  std::string scenario, sequence, method;
  std::optional<double> distance_m, angle_deg;
  bool eligible = false;  // a POI is in the phone's view and in some camera's
  bool fixed = false;
  double error_m = 0.0;  // on the floor (x, y)
  double error_3d_m = 0.0;
  double heading_error_deg = 0.0;
  // Signed: the fix's distance to the POI it used over the true distance, minus one.
  std::optional<double> scale_error;
  // Camera selection put first a camera that sees a POI in the phone's view.
  std::optional<bool> selection_right;
  std::string failure;
  double appearance_ncc = 0.0;
  double phone_ms = 0.0, pose_ms = 0.0;
};

// One walk replayed by one method and scored.
struct WalkAttempt {
  std::string scenario, sequence, method;
  WalkScore walk;
  SemanticScore semantic;
};

json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json SummarizeWalks(const std::vector<const WalkAttempt*>& walks) {
  std::vector<double> errors, drift;
  int arrived = 0, in_range = 0, checkpoints = 0, right = 0, sem_points = 0, sem_right = 0;
  int false_arrivals = 0, frames = 0, placed = 0, fix_attempts = 0, false_fixes = 0;
  std::vector<double> fix_errors;
  std::optional<int> sem_on_people;  // unset when no walk's rendering has people masks
  int sem_right_on_people = 0;       // of sem_on_people
  for (const WalkAttempt* w : walks) {
    errors.insert(errors.end(), w->walk.errors_m.begin(), w->walk.errors_m.end());
    drift.insert(drift.end(), w->walk.drift_pct.begin(), w->walk.drift_pct.end());
    arrived += w->walk.arrived;
    in_range += w->walk.length_m >= 20 && w->walk.length_m <= 60;
    false_arrivals += w->walk.arrived_while_far;
    frames += w->walk.frames;
    placed += w->walk.placed;
    fix_attempts += w->walk.fix_attempts;
    false_fixes += w->walk.false_fixes;
    fix_errors.insert(fix_errors.end(), w->walk.fix_errors_m.begin(), w->walk.fix_errors_m.end());
    for (const TurnCheckpoint& c : w->walk.checkpoints) {
      ++checkpoints;
      right += c.right;
    }
    sem_points += w->semantic.points;
    sem_right += w->semantic.right;
    if (w->semantic.on_people) {
      sem_on_people = sem_on_people.value_or(0) + *w->semantic.on_people;
      sem_right_on_people += w->semantic.right_on_people;
    }
  }
  const auto share = [](int a, int b) {
    return b ? json(static_cast<double>(a) / b) : json(nullptr);
  };
  return {{"walks", walks.size()},
          {"walks_20_60_m", in_range},
          {"arrived", arrived},
          {"arrival_rate", share(arrived, static_cast<int>(walks.size()))},
          {"false_arrivals", false_arrivals},
          {"placed_share", share(placed, frames)},
          {"error_median_m", Num(Percentile(errors, 0.5))},
          {"error_p95_m", Num(Percentile(errors, 0.95))},
          {"drift_pct_median", Num(Percentile(drift, 0.5))},
          {"drift_pct_p95", Num(Percentile(drift, 0.95))},
          {"checkpoints", checkpoints},
          {"checkpoints_right", right},
          {"fix_attempts", fix_attempts},
          {"fixes", fix_errors.size()},
          {"false_fixes", false_fixes},
          {"false_fix_rate", share(false_fixes, fix_attempts)},
          {"fix_error_median_m", Num(Percentile(fix_errors, 0.5))},
          {"fix_error_p95_m", Num(Percentile(fix_errors, 0.95))},
          {"semantic_points", sem_points},
          {"semantic_accuracy", share(sem_right, sem_points)},
          {"semantic_points_on_people", sem_on_people ? json(*sem_on_people) : json(nullptr)},
          {"semantic_accuracy_on_people",
           sem_on_people ? share(sem_right_on_people, *sem_on_people) : json(nullptr)}};
}

json Summarize(const std::vector<const Attempt*>& attempts) {
  std::vector<double> errors, headings, scales, phone_ms, pose_ms;
  int eligible = 0, fixed_eligible = 0, false_fixes = 0, fixes = 0, ranked = 0, ranked_right = 0;
  for (const Attempt* a : attempts) {
    eligible += a->eligible;
    if (a->selection_right) {
      ++ranked;
      ranked_right += *a->selection_right;
    }
    phone_ms.push_back(a->phone_ms);
    pose_ms.push_back(a->pose_ms);
    if (!a->fixed) continue;
    ++fixes;
    if (a->eligible) ++fixed_eligible;
    if (a->error_m > 2.0) ++false_fixes;
    errors.push_back(a->error_m);
    headings.push_back(a->heading_error_deg);
    if (a->scale_error) scales.push_back(std::abs(*a->scale_error));
  }
  double mean = 0;
  for (double e : errors) mean += e;
  mean = errors.empty() ? std::numeric_limits<double>::quiet_NaN()
                        : mean / static_cast<double>(errors.size());
  const auto num = Num;
  return {
      {"attempts", attempts.size()},
      {"eligible", eligible},
      {"fixes", fixes},
      {"fix_rate", eligible ? json(static_cast<double>(fixed_eligible) / eligible) : json(nullptr)},
      {"false_fixes", false_fixes},
      {"selection_top1", ranked ? json(static_cast<double>(ranked_right) / ranked) : json(nullptr)},
      {"false_fix_rate", attempts.empty() ? json(nullptr)
                                          : json(static_cast<double>(false_fixes) /
                                                 static_cast<double>(attempts.size()))},
      {"error_mean_m", num(mean)},
      {"error_median_m", num(Percentile(errors, 0.5))},
      {"error_p95_m", num(Percentile(errors, 0.95))},
      {"heading_error_median_deg", num(Percentile(headings, 0.5))},
      {"scale_error_median", num(Percentile(scales, 0.5))},
      {"scale_error_p95", num(Percentile(scales, 0.95))},
      {"phone_features_ms_median", num(Percentile(phone_ms, 0.5))},
      {"pose_ms_median", num(Percentile(pose_ms, 0.5))}};
}

std::string Cell(const json& v, int precision = 2) {
  if (v.is_null()) return "-";
  std::ostringstream out;
  if (v.is_number_float()) {
    out << std::fixed << std::setprecision(precision) << v.get<double>();
  } else {
    out << v.dump();
  }
  return out.str();
}

// The folder a scenario's rendering (and its walks' tracks) is cached in.
fs::path RenderingFolder(const EvalArgs& args, const config::ScenarioSpec& spec) {
  const uint64_t seed = args.seed.value_or(spec.seed);
  const std::string work = args.work.empty() ? "build-eval" : args.work;
  return fs::path(work) / (spec.name + "-seed" + std::to_string(seed));
}

// An exclusive lock on a rendering folder while one eval renders into it and replays its walks:
// two evals writing the same tracks would read each other's half-written files.
class FolderLock {
 public:
  explicit FolderLock(int fd) : fd_(fd) {}
  FolderLock(FolderLock&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  FolderLock& operator=(FolderLock&&) = delete;
  ~FolderLock() {
    if (fd_ >= 0) ::close(fd_);  // also releases the lock
  }

 private:
  int fd_;
};

// The lock on `folder`, or why it cannot be had: the exit code (kBadInput for a folder that
// cannot be made or written, kCannotDo when another eval holds it: no waiting) and the message.
struct TakenLock {
  std::optional<FolderLock> lock;
  int exit_code = kOk;
  std::string message;
};
TakenLock TakeFolderLock(const fs::path& folder) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) return {std::nullopt, kBadInput, folder.string() + ": " + ec.message()};
  const std::string path = (folder / ".eval.lock").string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return {std::nullopt, kBadInput, path + ": " + std::strerror(errno)};
  FolderLock lock(fd);
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return {std::move(lock), kOk, ""};
  if (errno != EWOULDBLOCK) {
    return {std::nullopt, kInternalError, "cannot lock " + path + ": " + std::strerror(errno)};
  }
  return {std::nullopt, kCannotDo,
          folder.string() +
              " is in use by another camnav eval: wait for it to end, or give this one another "
              "--work folder"};
}

// Renders `scenario` into `out` unless a rendering of the same file and seed is there.
std::optional<std::string> Rendered(const std::string& scenario, const EvalArgs& args,
                                    const config::ScenarioSpec& spec, const fs::path& out) {
  const uint64_t seed = args.seed.value_or(spec.seed);
  const fs::path manifest = out / "manifest.json";
  if (fs::exists(manifest)) {
    std::ifstream in(manifest);
    const json m = json::parse(in, nullptr, false);
    if (!m.is_discarded() && m.value("scenario", "") == fs::absolute(scenario).string() &&
        m.value("seed", uint64_t{0}) == seed && m.value("renderer", 0) == kRendererVersion &&
        fs::last_write_time(manifest) >= fs::last_write_time(scenario)) {
      if (m.value("sensors", 1) != kSensorsVersion) {
        std::cerr << "eval: writing the sensor readings of " << out.string() << " again\n";
        if (RunSim(scenario, out.string(), seed, args.jobs, std::cerr, true) != kOk) {
          return std::nullopt;
        }
      }
      return out.string();
    }
  }
  std::cerr << "eval: rendering " << scenario << " into " << out.string() << "\n";
  if (RunSim(scenario, out.string(), seed, args.jobs, std::cerr) != kOk) return std::nullopt;
  return out.string();
}

// The walks of a rendering: each replayed through `camnav replay`'s code as a user's recording
// would be (the phone's frames and sensor readings, the cameras' footage in step), then scored.
int EvalWalks(const std::string& name, const fs::path& dir, const json& manifest, const Building& b,
              const EvalArgs& args, std::vector<WalkAttempt>& out) {
  const std::string building_path = (dir / manifest["building"].get<std::string>()).string();
  const RouteGraph graph(b);
  for (const json& seq : manifest["sequences"]) {
    if (seq["kind"] != "walk") continue;
    const std::string id = seq["id"];
    std::vector<json> truth;
    if (const auto bad = ReadJsonLines((dir / seq["truth"].get<std::string>()).string(), truth)) {
      std::cerr << "camnav eval: " << *bad << "\n";
      return kInternalError;
    }
    std::vector<config::Problem> problems;
    const auto phone =
        config::LoadIntrinsicsFile((dir / seq["intrinsics"].get<std::string>()).string(), problems);
    if (!phone || truth.empty()) return kInternalError;
    // The turns to check: those of the route from the landmark nearest the walk's true start.
    std::optional<Route> reference;
    const auto start = NearestLandmark(b, truth.front());
    const auto dest = FindDestination(b, seq.value("to", ""));
    if (start && dest.landmark) reference = ShortestRoute(b, graph, *start, *dest.landmark);
    for (const std::string& method : args.methods) {
      ReplayArgs r;
      r.building = building_path;
      r.phone_video = (dir / seq["frames"].get<std::string>()).string();
      r.phone_intrinsics = (dir / seq["intrinsics"].get<std::string>()).string();
      r.sensors = (dir / seq["sensors"].get<std::string>()).string();
      r.camera_start_s = seq.value("start_t", 0.0);
      r.to = seq.value("to", "");
      r.method = method;
      r.vocabulary = args.vocabulary;
      r.attitude = args.attitude;
      r.steps = args.steps;
      r.out = (dir / (id + "." + method + ".track.jsonl")).string();
      r.semantic_out = (dir / (id + "." + method + ".semantic.json")).string();
      std::ostringstream log;
      std::cerr << "eval: replaying " << name << " " << id << " (" << method << ")\n";
      if (const int rc = RunReplay(r, log); rc != kOk) {
        std::cerr << "camnav eval: " << id << ": replay failed\n" << log.str();
        return rc;
      }
      std::vector<json> track;
      if (const auto bad = ReadJsonLines(r.out, track)) {
        std::cerr << "camnav eval: " << *bad << "\n";
        return kInternalError;
      }
      std::ifstream sem(r.semantic_out);
      const json semantic = json::parse(sem, nullptr, false);
      WalkAttempt w;
      w.scenario = name;
      w.sequence = id;
      w.method = method;
      w.walk = ScoreWalk(b, truth, track, reference && reference->ok ? &*reference : nullptr);
      if (!semantic.is_discarded()) {
        w.semantic = ScoreSemantic(b, *phone, truth, semantic, dir);
      }
      out.push_back(std::move(w));
    }
  }
  return kOk;
}

int EvalScenario(const std::string& scenario, const EvalArgs& args, std::vector<Attempt>& out,
                 std::vector<WalkAttempt>& walks_out) {
  const auto loaded = config::LoadScenarioFile(scenario);
  if (!loaded.scenario) {
    for (const auto& e : loaded.errors) std::cerr << scenario << ": " << e.ToString() << "\n";
    return kBadInput;
  }
  const fs::path folder = RenderingFolder(args, *loaded.scenario);
  const TakenLock taken = TakeFolderLock(folder);
  if (!taken.lock) {
    std::cerr << "camnav eval: --work: " << taken.message << "\n";
    return taken.exit_code;
  }
  const auto dir = Rendered(scenario, args, *loaded.scenario, folder);
  if (!dir) return kBadInput;
  // Locate on one thread, as a session does (OpenCV's own pool makes BRISK several times slower
  // here, and times would not compare with scripts/bench-locate).
  const int opencv_threads = cv::getNumThreads();
  cv::setNumThreads(1);
  struct RestoreThreads {
    int n;
    ~RestoreThreads() { cv::setNumThreads(n); }
  } restore{opencv_threads};
  std::ifstream mf(fs::path(*dir) / "manifest.json");
  const json manifest = json::parse(mf);
  const auto building =
      config::LoadBuildingFile((fs::path(*dir) / manifest["building"].get<std::string>()).string());
  if (!building.ok()) {
    std::cerr << *dir << "/building.json: not valid\n";
    return kInternalError;
  }
  const Building& b = *building.building;
  std::vector<config::Problem> problems;
  const auto phone =
      config::LoadIntrinsicsFile((fs::path(*dir) / "phone/intrinsics.json").string(), problems);
  if (!phone) return kInternalError;
  LocateOptions options;
  options.phone_features.type = *ParseFeatureType(args.features);
  options.align_poi = args.align;
  options.max_cameras = args.max_cameras;
  options.poi_tilts_deg = args.poi_tilts;
  std::string vocabulary_error;
  options.vocabulary = config::LoadVocabularyOption(args.vocabulary, vocabulary_error);
  if (!vocabulary_error.empty()) {
    std::cerr << "camnav eval: --vocabulary: " << vocabulary_error << "\n";
    return kBadInput;
  }
  // POIs some camera can see: a phone frame showing one of them is eligible for a fix.
  std::set<std::string> anchored;
  for (const Poi& p : b.pois()) {
    if (!p.views.empty()) anchored.insert(p.id);
  }
  std::vector<LocateMethod> methods;
  for (const std::string& m : args.methods) methods.push_back(*ParseLocateMethod(m));
  std::map<std::pair<size_t, size_t>, CameraFrameFeatures> frame_cache;
  for (const json& seq : manifest["sequences"]) {
    if (seq["kind"] != "pose") continue;
    std::ifstream tf(fs::path(*dir) / seq["truth"].get<std::string>());
    std::string line;
    std::getline(tf, line);
    const json truth = json::parse(line);
    const cv::Mat image = cv::imread((fs::path(*dir) / truth["file"].get<std::string>()).string(),
                                     cv::IMREAD_GRAYSCALE);
    std::vector<CameraFrameFeatures> frames;
    for (const auto& [cam_id, index] : truth["camera_frames"].items()) {
      const auto cam = b.FindCamera(cam_id);
      if (!cam) continue;
      const auto key = std::make_pair(*cam, index.get<size_t>());
      auto it = frame_cache.find(key);
      if (it == frame_cache.end()) {
        char name[32];
        std::snprintf(name, sizeof name, "%05zu.png", key.second);
        const cv::Mat frame =
            cv::imread((fs::path(*dir) / "cameras" / cam_id / name).string(), cv::IMREAD_GRAYSCALE);
        it = frame_cache.emplace(key, PrepareCameraFrame(b, *cam, frame, options, methods)).first;
      }
      frames.push_back(it->second);
    }
    // What the phone's sensors said with the frame (not ground truth: a noisy reading).
    std::optional<Eigen::Vector3d> gravity;
    if (args.gravity && seq.contains("sensors")) {
      std::ifstream sf(fs::path(*dir) / seq["sensors"].get<std::string>());
      std::string sensor_line;
      if (std::getline(sf, sensor_line)) {
        const json g = json::parse(sensor_line, nullptr, false);
        if (!g.is_discarded() && g.contains("gravity")) {
          gravity = Eigen::Vector3d(g["gravity"][0], g["gravity"][1], g["gravity"][2]);
        }
      }
    }
    bool eligible = false;
    std::set<size_t> seeing;  // cameras with a view of a POI the phone sees
    for (const json& v : truth["visible_pois"]) {
      if (anchored.count(v["id"]) && v["pixels"].get<int>() >= kMinPoiPixels) {
        eligible = true;
        for (const PoiView& view : b.pois()[*b.FindPoi(v["id"].get<std::string>())].views) {
          seeing.insert(view.camera);
        }
      }
    }
    for (const std::string& method : args.methods) {
      Attempt a;
      a.scenario = loaded.scenario->name;
      a.sequence = seq["id"];
      a.method = method;
      a.eligible = eligible;
      if (seq.contains("distance_m")) a.distance_m = seq["distance_m"].get<double>();
      if (seq.contains("angle_deg")) a.angle_deg = std::abs(seq["angle_deg"].get<double>());
      LocateReport t;
      t.want_camera_ranking = options.vocabulary != nullptr;
      const Fix fix =
          LocateImage(b, image, *phone, frames, gravity, *ParseLocateMethod(method), options, &t);
      a.phone_ms = t.phone_features_ms;
      if (eligible && options.vocabulary && !t.camera_ranking.empty()) {
        a.selection_right = seeing.count(frames[t.camera_ranking[0]].camera) > 0;
      }
      a.pose_ms = t.pose_ms;
      a.fixed = fix.ok;
      a.failure = fix.failure;
      a.appearance_ncc = fix.appearance_ncc;
      if (fix.ok) {
        const Eigen::Vector3d gt(truth["position"][0], truth["position"][1], truth["position"][2]);
        a.error_m = (fix.position_in_floor.head<2>() - gt.head<2>()).norm();
        a.error_3d_m = (fix.position_in_floor - gt).norm();
        if (fix.poi) {
          const Eigen::Vector3d& c = b.pois()[*fix.poi].position_in_floor;
          const double truth_distance = (gt - c).norm();
          if (truth_distance > 0.1) {
            a.scale_error = (fix.position_in_floor - c).norm() / truth_distance - 1.0;
          }
        }
        a.heading_error_deg =
            std::abs(std::remainder(fix.heading_deg - truth["heading_deg"].get<double>(), 360.0));
      }
      out.push_back(a);
    }
  }
  return EvalWalks(loaded.scenario->name, *dir, manifest, b, args, walks_out);
}

// The walks' table: one row per walk and method, then each method's total.
void PrintWalks(const json& report) {
  std::cout << std::left << std::setw(58) << "walk" << std::right << std::setw(7) << "m"
            << std::setw(8) << "placed" << std::setw(8) << "arrived" << std::setw(8) << "median"
            << std::setw(8) << "p95" << std::setw(9) << "drift.md" << std::setw(9) << "drift95"
            << std::setw(7) << "turns" << std::setw(10) << "semantic" << std::setw(11)
            << "false fix"
            << "\n";
  const auto pct = [](const json& v) {
    return v.is_null() ? std::string("-") : Cell(json(100.0 * v.get<double>()), 1) + "%";
  };
  const auto row = [&](const std::string& name, const json& s, const std::string& length,
                       const std::string& arrived) {
    std::cout << std::left << std::setw(58) << name.substr(0, 57) << std::right << std::setw(7)
              << length << std::setw(8) << pct(s["placed_share"]) << std::setw(8) << arrived
              << std::setw(8) << Cell(s["error_median_m"]) << std::setw(8) << Cell(s["error_p95_m"])
              << std::setw(9) << Cell(s["drift_pct_median"], 1) << std::setw(9)
              << Cell(s["drift_pct_p95"], 1) << std::setw(7)
              << (std::to_string(s["checkpoints_right"].get<int>()) + "/" +
                  std::to_string(s["checkpoints"].get<int>()))
              << std::setw(10) << pct(s["semantic_accuracy"]) << std::setw(11)
              << (std::to_string(s["false_fixes"].get<int>()) + "/" +
                  std::to_string(s["fixes"].get<size_t>()))
              << "\n";
  };
  for (const json& w : report["walks"]) {
    row(w["method"].get<std::string>() + " | " + w["scenario"].get<std::string>() + " | " +
            w["sequence"].get<std::string>(),
        w, Cell(w["length_m"], 1), w["arrived"].get<int>() ? "yes" : "no");
  }
  for (const auto& [k, s] : report["walk_total"].items()) {
    row("WALKS " + k + " (" + std::to_string(s["walks_20_60_m"].get<int>()) + " of 20-60 m)", s,
        std::to_string(s["walks"].get<int>()) + " w",
        std::to_string(s["arrived"].get<int>()) + "/" + std::to_string(s["walks"].get<int>()));
  }
  std::cout << "walks: placed = frames with a position; arrived = \"arrived\" said within 2 m of "
               "the destination; errors in metres on the floor over placed frames; drift = error "
               "gained since the last fix per distance walked (%); turns = the right instruction "
               "at each turn of the route; semantic = map points labelled with the true area; "
               "false fix = fixes whose own position is more than 2 m off, of the fixes given\n";
}

int RunEval(const EvalArgs& args) {
  for (const auto& m : args.methods) {
    if (!ParseLocateMethod(m)) {
      std::cerr << "camnav eval: --method " << m << " is not available (anchor, isat, auto)\n";
      return kBadInput;
    }
  }
  if (!ParseFeatureType(args.features)) {
    std::cerr << "camnav eval: --features must be brisk, orb or sift\n";
    return kBadInput;
  }
  std::vector<std::string> scenarios;
  if (!args.scenario.empty()) scenarios.push_back(args.scenario);
  for (const std::string& suite : args.suites) {
    std::error_code ec;
    std::vector<std::string> found;
    for (const auto& e : fs::recursive_directory_iterator(suite, ec)) {
      const std::string p = e.path().string();
      if (p.size() > 14 && p.substr(p.size() - 14) == ".scenario.json") found.push_back(p);
    }
    if (ec) {
      std::cerr << "camnav eval: --suite " << suite << ": " << ec.message() << "\n";
      return kBadInput;
    }
    std::sort(found.begin(), found.end());
    scenarios.insert(scenarios.end(), found.begin(), found.end());
  }
  if (scenarios.empty()) {
    std::cerr << "camnav eval: give --scenario or a --suite holding *.scenario.json files\n";
    return kBadInput;
  }
  std::vector<Attempt> attempts;
  std::vector<WalkAttempt> walks;
  for (const auto& s : scenarios) {
    if (const int rc = EvalScenario(s, args, attempts, walks); rc != kOk) return rc;
  }
  // Groups: per method, per scenario and sweep cell; and per method overall.
  std::map<std::string, std::vector<const Attempt*>> groups;
  std::map<std::string, std::vector<const Attempt*>> totals, ranges;
  for (const Attempt& a : attempts) {
    std::ostringstream key;
    key << a.method << " | " << a.scenario;
    if (a.distance_m && a.eligible) key << " | d=" << *a.distance_m << "m a=" << *a.angle_deg;
    if (!a.eligible) key << " | no POI in view";
    groups[key.str()].push_back(&a);
    totals[a.method].push_back(&a);
    // The range the localization targets are stated for (iSAT's sweeps up to 15 m and 45 deg).
    if (a.distance_m && a.eligible && *a.distance_m >= 5 && *a.distance_m <= 15 &&
        *a.angle_deg >= 15 && *a.angle_deg <= 45) {
      ranges[a.method].push_back(&a);
    }
  }
  json report = {{"features", args.features}, {"gravity", args.gravity},
                 {"attitude", args.attitude}, {"steps", args.steps},
                 {"align", args.align},       {"groups", json::object()},
                 {"total", json::object()},   {"cases", json::array()}};
  for (const auto& [k, v] : groups) report["groups"][k] = Summarize(v);
  for (const auto& [k, v] : totals) report["total"][k] = Summarize(v);
  for (const auto& [k, v] : ranges) report["range_5_15m_15_45deg"][k] = Summarize(v);
  for (const Attempt& a : attempts) {
    report["cases"].push_back(
        {{"scenario", a.scenario},
         {"sequence", a.sequence},
         {"method", a.method},
         {"eligible", a.eligible},
         {"fixed", a.fixed},
         {"error_m", a.fixed ? json(a.error_m) : json(nullptr)},
         {"heading_error_deg", a.fixed ? json(a.heading_error_deg) : json(nullptr)},
         {"scale_error", a.scale_error ? json(*a.scale_error) : json(nullptr)},
         {"appearance_ncc", a.appearance_ncc},
         {"failure", a.failure}});
  }
  std::map<std::string, std::vector<const WalkAttempt*>> walk_totals;
  report["walks"] = json::array();
  for (const WalkAttempt& w : walks) {
    walk_totals[w.method].push_back(&w);
    json cps = json::array();
    for (const TurnCheckpoint& c : w.walk.checkpoints) {
      cps.push_back({{"landmark", c.landmark},
                     {"expected", c.expected},
                     {"frame", c.frame},
                     {"shown", c.shown},
                     {"shown_at", c.shown_at},
                     {"right", c.right}});
    }
    json one = SummarizeWalks({&w});
    one.update({{"scenario", w.scenario},
                {"sequence", w.sequence},
                {"method", w.method},
                {"frames", w.walk.frames},
                {"placed", w.walk.placed},
                {"length_m", w.walk.length_m},
                {"arrived_at", w.walk.arrived_at ? json(*w.walk.arrived_at) : json(nullptr)},
                {"semantic_position_error_median_m", w.semantic.position_error_median_m
                                                         ? json(*w.semantic.position_error_median_m)
                                                         : json(nullptr)},
                {"semantic_confusion", w.semantic.confusion},
                {"turn_checkpoints", cps}});
    report["walks"].push_back(one);
  }
  for (const auto& [k, v] : walk_totals) report["walk_total"][k] = SummarizeWalks(v);
  if (args.json) {
    std::cout << report.dump(1) << "\n";
    return kOk;
  }
  if (!walks.empty()) PrintWalks(report);
  if (attempts.empty()) return kOk;
  std::cout << std::left << std::setw(58) << "group" << std::right << std::setw(5) << "n"
            << std::setw(7) << "fix%" << std::setw(6) << "false" << std::setw(8) << "mean"
            << std::setw(8) << "median" << std::setw(8) << "p95" << std::setw(9) << "head.med"
            << std::setw(8) << "scale%" << std::setw(9) << "ms.feat" << std::setw(9) << "ms.pose"
            << "\n";
  auto row = [](const std::string& name, const json& s) {
    std::cout << std::left << std::setw(58) << name.substr(0, 57) << std::right << std::setw(5)
              << s["attempts"].get<size_t>() << std::setw(7)
              << (s["fix_rate"].is_null() ? std::string("-")
                                          : Cell(json(100.0 * s["fix_rate"].get<double>()), 0))
              << std::setw(6) << s["false_fixes"].get<int>() << std::setw(8)
              << Cell(s["error_mean_m"]) << std::setw(8) << Cell(s["error_median_m"])
              << std::setw(8) << Cell(s["error_p95_m"]) << std::setw(9)
              << Cell(s["heading_error_median_deg"]) << std::setw(8)
              << (s["scale_error_median"].is_null()
                      ? std::string("-")
                      : Cell(json(100.0 * s["scale_error_median"].get<double>()), 1))
              << std::setw(9) << Cell(s["phone_features_ms_median"], 0) << std::setw(9)
              << Cell(s["pose_ms_median"], 0) << "\n";
  };
  for (const auto& [k, s] : report["groups"].items()) row(k, s);
  for (const auto& [k, s] : report["range_5_15m_15_45deg"].items()) {
    row("RANGE 5-15 m, 15-45 deg " + k, s);
  }
  for (const auto& [k, s] : report["total"].items()) row("TOTAL " + k, s);
  std::cout << "errors in metres on the floor; a false fix is a fix more than 2 m off; fix% counts "
               "frames showing a POI that a camera sees\n";
  return kOk;
}

}  // namespace

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(idx));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

void AddEvalCommand(CLI::App& app, CommandContext& context) {
  auto* cmd = app.add_subcommand("eval", "Score localization on rendered scenarios");
  auto a = std::make_shared<EvalArgs>();
  cmd->add_option("--scenario", a->scenario, "A *.scenario.json file");
  cmd->add_option("--suite", a->suites, "A folder of *.scenario.json files (may repeat)");
  cmd->add_option("--method", a->methods, "Methods to compare (anchor, isat, auto)")
      ->capture_default_str();
  cmd->add_option("--features", a->features, "brisk, orb or sift")->capture_default_str();
  cmd->add_option("--work", a->work, "Where renderings are cached (default build-eval/)");
  cmd->add_option("--seed", a->seed, "Render with this seed instead of the scenario's");
  cmd->add_option("--jobs", a->jobs, "Threads to render with")->check(CLI::Range(1, 64));
  cmd->add_flag("--json", a->json, "Print one JSON document");
  cmd->add_option("--vocabulary", a->vocabulary,
                  "Vocabulary file for camera selection (default: the shipped one; none: off)");
  cmd->add_option("--max-cameras", a->max_cameras, "Cameras camera selection keeps per frame")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--poi-tilt", a->poi_tilts,
                  "Also anchor a view of each POI this many degrees from its normal (may repeat)")
      ->check(CLI::Range(-80.0, 80.0));
  cmd->add_flag("!--no-align", a->align, "Skip the POI region alignment after the feature pose");
  cmd->add_flag("!--no-gravity", a->gravity,
                "Withhold the phones' gravity readings (iSAT's upright-phone assumption)");
  cmd->add_flag("!--no-attitude", a->attitude,
                "Withhold the walks' attitude readings (phones without a gyroscope)");
  cmd->add_flag("--steps,!--no-steps", a->steps,
                "Dead-reckon the walks' simulated steps with the attitude (the default; "
                "--no-steps withholds them)");
  cmd->callback([&context, a] { context.exit_code = RunEval(*a); });
}

}  // namespace camnav::tools
