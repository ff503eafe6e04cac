// camnav sim --scenario S.scenario.json --out DIR [--seed N] [--jobs J]: renders a scenario into
// camera footage, phone frames, intrinsics files and ground truth (docs/scenario-format.md).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <mutex>
#include <random>
#include <thread>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "config/building_json.h"
#include "config/building_loader.h"
#include "config/scenario.h"
#include "core/sim/building_scene.h"
#include "core/sim/motion.h"
#include "core/sim/nuisance.h"
#include "core/sim/render.h"
#include "tools/commands.h"
#include "tools/sim_textures.h"

namespace camnav::tools {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A uniformly chosen index below n.
size_t Pick(std::mt19937_64& rng, size_t n) {
  return std::uniform_int_distribution<size_t>(0, n - 1)(rng);
}

uint64_t Mix(uint64_t seed, const std::string& salt) {
  uint64_t h = seed ^ 0x9e3779b97f4a7c15ull;
  for (char c : salt) h = (h ^ static_cast<uint8_t>(c)) * 0x100000001b3ull;
  return h;
}

cv::Mat ReadImage(const std::string& path) {
  return path.empty() ? cv::Mat() : cv::imread(path, cv::IMREAD_COLOR);
}

std::string DefaultPhoto(const char* name) {
  const fs::path p = fs::path(config::kOpenCvSampleDir) / name;
  return fs::is_regular_file(p) ? p.string() : std::string();
}

std::string FrameName(size_t index, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%05zu.%s", index, ext);
  return buf;
}

// Runs task(i) for i in [0, n) on `jobs` threads; the first exception is rethrown.
void ParallelFor(size_t n, int jobs, const std::function<void(size_t)>& task) {
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  std::vector<std::thread> threads;
  for (int j = 0; j < std::max(1, jobs); ++j) {
    threads.emplace_back([&] {
      for (size_t i = next++; i < n; i = next++) {
        try {
          task(i);
        } catch (...) {
          const std::lock_guard lock(error_mutex);
          if (!error) error = std::current_exception();
          next = n;
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

struct Frame {  // one phone frame to render
  size_t sequence = 0;
  size_t index = 0;
  sim::PhonePose pose;
  double t = 0.0;                                  // on the scenario's timeline
  Eigen::Vector2d blur = Eigen::Vector2d::Zero();  // image motion during the exposure, px
};

struct Sequence {
  const config::SequenceSpec* spec = nullptr;
  double t0 = 0.0;
  double t1 = 0.0;
  double fps = 1.0;
  size_t first_frame = 0;
  size_t frames = 0;
};

class Simulation {
 public:
  Simulation(const config::ScenarioSpec& spec, std::shared_ptr<const Building> building,
             size_t floor, uint64_t seed, std::string out, int jobs)
      : spec_(spec),
        b_(std::move(building)),
        floor_(floor),
        seed_(seed),
        out_(std::move(out)),
        jobs_(jobs) {}

  int Run(std::ostream& report);
  // Only the phone's sensor readings again (sensors.jsonl), into a rendering of the same
  // scenario and seed made by an older sensor model: the frames are as they were.
  int RunSensors(const fs::path& manifest_path, std::ostream& report);

 private:
  void BuildStyle();
  void PlacePosters(sim::SceneStyle& style, const std::vector<std::string>& photos);
  void LayOutTimeline();
  size_t DayAt(double t) const;
  sim::Scene SceneAt(double t, size_t day) const;
  sim::PhonePose PoseFor(const config::SequenceSpec& seq) const;
  void RenderCameras(json& manifest);
  void RenderPhone(json& manifest);
  void WriteBuilding();
  std::vector<int> StepCounts(const Sequence& s) const;
  void WriteSensors() const;
  struct Visible {
    std::vector<json> pois;    // {id, pixels}
    std::vector<json> people;  // {label, position, direction, height_m, width_m}
  };
  Visible VisibleIn(const sim::Rendering& r, const sim::Scene& scene, double t) const;
  Eigen::Quaterniond Attitude(size_t frame, std::mt19937_64& rng) const;

  const config::ScenarioSpec& spec_;
  std::shared_ptr<const Building> b_;
  size_t floor_;
  uint64_t seed_;
  std::string out_;
  int jobs_;
  sim::Scene static_scene_;
  std::vector<sim::Person> people_;
  std::vector<std::shared_ptr<const sim::Texture>> people_textures_;
  std::vector<Sequence> sequences_;
  std::vector<Frame> frames_;
  double duration_ = 1.0;
  std::vector<std::string> warnings_;
};

void Simulation::PlacePosters(sim::SceneStyle& style, const std::vector<std::string>& photos) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> segments;
  for (const Wall& w : b_->walls()) {
    if (w.floor != floor_) continue;
    for (size_t i = 0; i + 1 < w.polyline.size(); ++i) {
      if ((w.polyline[i + 1] - w.polyline[i]).norm() >= 1.6) {
        segments.emplace_back(w.polyline[i], w.polyline[i + 1]);
      }
    }
  }
  if (segments.empty() || photos.empty()) return;
  std::mt19937_64 rng(Mix(seed_, "posters"));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < spec_.posters; ++k) {
    const auto& [p, q] = segments[Pick(rng, segments.size())];
    const Eigen::Vector2d along = (q - p).normalized();
    Eigen::Vector2d normal(-along.y(), along.x());
    if (unit(rng) < 0.5) normal = -normal;
    const Eigen::Vector2d at = p + (0.2 + 0.6 * unit(rng)) * (q - p);
    sim::Poster poster;
    poster.width_m = 0.5 + 0.5 * unit(rng);
    const std::string& file = photos[Pick(rng, photos.size())];
    const cv::Mat img = ReadImage(file);
    if (img.empty()) continue;
    poster.height_m = poster.width_m * img.rows / img.cols;
    poster.center_in_floor = Eigen::Vector3d(at.x(), at.y(), 1.5);
    poster.normal_in_floor = Eigen::Vector3d(normal.x(), normal.y(), 0.0);
    poster.texture = std::make_shared<sim::Texture>(img);
    poster.name = fs::path(file).filename().string();
    style.posters.push_back(poster);
  }
}

void Simulation::BuildStyle() {
  sim::SceneStyle style;
  style.wall = std::make_shared<sim::Texture>(WallTexture(
      ReadImage(spec_.wall_texture.empty() ? DefaultPhoto(kDefaultWallPhoto) : spec_.wall_texture),
      Mix(seed_, "wall")));
  style.floor = std::make_shared<sim::Texture>(
      FloorTexture(ReadImage(spec_.floor_texture.empty() ? DefaultPhoto(kDefaultFloorPhoto)
                                                         : spec_.floor_texture),
                   Mix(seed_, "floor")));
  style.ceiling = std::make_shared<sim::Texture>(
      spec_.ceiling_texture.empty() ? CeilingTexture() : ReadImage(spec_.ceiling_texture));
  for (size_t i = 0; i < b_->pois().size(); ++i) {
    const Poi& poi = b_->pois()[i];
    if (poi.floor != floor_ || !poi.plane) continue;
    const auto it = spec_.poi_textures.find(poi.id);
    cv::Mat tex;
    if (it != spec_.poi_textures.end()) {
      tex = ReadImage(it->second);
    } else {
      const uint64_t h = Mix(0, poi.id);
      const cv::Mat logo = ReadImage(DefaultPhoto(kDefaultLogos[h % std::size(kDefaultLogos)]));
      tex = SignTexture(poi.name, logo, poi.plane->width_m, poi.plane->height_m, h);
    }
    if (!tex.empty()) style.poi_textures[poi.id] = std::make_shared<sim::Texture>(tex);
  }
  std::vector<std::string> posters = spec_.poster_textures;
  if (posters.empty()) {
    for (const char* name : kDefaultLogos) {
      if (auto p = DefaultPhoto(name); !p.empty()) posters.push_back(p);
    }
  }
  PlacePosters(style, posters);
  auto built = sim::BuildScene(*b_, floor_, style);
  for (auto& p : built.problems) warnings_.push_back(p);
  static_scene_ = std::move(built.scene);

  people_ =
      sim::RandomPeople(*b_, floor_, spec_.people, spec_.people_speed_mps, Mix(seed_, "people"));
  std::vector<std::string> clothes = spec_.people_textures;
  if (clothes.empty()) {
    for (const char* name : kDefaultClothes) {
      if (auto p = DefaultPhoto(name); !p.empty()) clothes.push_back(p);
    }
  }
  for (const sim::Person& person : people_) {
    const cv::Mat photo =
        clothes.empty() ? cv::Mat()
                        : ReadImage(clothes[static_cast<size_t>(person.label) % clothes.size()]);
    const int h = 192;
    const int w = std::max(8, static_cast<int>(h * person.width_m / person.height_m));
    people_textures_.push_back(std::make_shared<sim::Texture>(
        ClothesTexture(photo, w, h, Mix(seed_, "person" + std::to_string(person.label))),
        sim::PersonSilhouette(w, h)));
  }
}

sim::PhonePose Simulation::PoseFor(const config::SequenceSpec& seq) const {
  if (seq.position) {
    return sim::MakePhonePose(*seq.position, seq.yaw_deg, seq.pitch_deg, seq.roll_deg);
  }
  const Poi& poi = b_->pois()[*b_->FindPoi(seq.poi)];
  Eigen::Vector2d n = Eigen::Vector2d::UnitX();
  if (poi.plane) n = poi.plane->normal_in_floor.head<2>();
  if (n.norm() < 1e-6) n = Eigen::Vector2d::UnitX();
  n.normalize();
  const double a = seq.angle_deg * M_PI / 180.0;
  const Eigen::Vector2d dir(std::cos(a) * n.x() - std::sin(a) * n.y(),
                            std::sin(a) * n.x() + std::cos(a) * n.y());
  const Eigen::Vector2d at = poi.position_in_floor.head<2>() + seq.distance_m * dir;
  const Eigen::Vector2d look = -dir;
  const double yaw = std::atan2(look.y(), look.x()) * 180.0 / M_PI;
  const double pitch =
      std::atan2(seq.height_m - poi.position_in_floor.z(), seq.distance_m) * 180.0 / M_PI;
  return sim::MakePhonePose(Eigen::Vector3d(at.x(), at.y(), seq.height_m), yaw,
                            pitch + seq.pitch_deg, seq.roll_deg);
}

void Simulation::LayOutTimeline() {
  double t = 0.0;
  for (const config::SequenceSpec& seq : spec_.sequences) {
    Sequence s;
    s.spec = &seq;
    s.t0 = t;
    s.first_frame = frames_.size();
    std::vector<sim::PhonePose> poses;
    if (seq.kind == config::SequenceSpec::Kind::kWalk) {
      sim::PhoneWalk walk = seq.walk;
      if (!seq.look_at.empty()) {
        walk.look_first_at_in_floor = b_->pois()[*b_->FindPoi(seq.look_at)].position_in_floor;
      }
      poses = sim::SamplePhoneWalk(walk, Mix(seed_, "walk:" + seq.id));
      s.fps = seq.walk.fps;
    } else {
      poses.push_back(PoseFor(seq));
      s.fps = 1.0;
    }
    for (size_t i = 0; i < poses.size(); ++i) {
      Frame f;
      f.sequence = sequences_.size();
      f.index = i;
      f.pose = poses[i];
      f.t = t + poses[i].t;
      if (i > 0) {
        // Image motion of the centre ray over the exposure time.
        const Eigen::Matrix3d delta =
            poses[i].cam_from_floor.rotation * poses[i - 1].cam_from_floor.rotation.transpose();
        const Eigen::Vector3d ahead = delta * Eigen::Vector3d::UnitZ();
        const double dt = poses[i].t - poses[i - 1].t;
        if (dt > 0 && ahead.z() > 0) {
          f.blur = Eigen::Vector2d(spec_.phone.fx * ahead.x() / ahead.z(),
                                   spec_.phone.fy * ahead.y() / ahead.z()) *
                   (spec_.exposure_time_s / dt);
        }
      }
      frames_.push_back(f);
    }
    s.frames = poses.size();
    s.t1 = t + (poses.empty() ? 0.0 : poses.back().t);
    t = s.t1 + 1.0;
    sequences_.push_back(s);
  }
  duration_ = std::max(1.0, t);
}

size_t Simulation::DayAt(double t) const {
  for (const Sequence& s : sequences_) {
    if (t >= s.t0 - 0.5 && t <= s.t1 + 0.5) return s.spec->day;
  }
  return 0;
}

sim::Scene Simulation::SceneAt(double t, size_t day) const {
  sim::Scene scene = static_scene_;
  const config::DaySpec& d = spec_.days[std::min(day, spec_.days.size() - 1)];
  scene.lighting.ambient = d.ambient;
  scene.lighting.tint = d.tint;
  for (auto& l : scene.lighting.lights) l.intensity *= d.light_scale;
  for (size_t i = 0; i < people_.size(); ++i) {
    for (auto& s : sim::PersonSurfaces(people_[i], t, people_textures_[i])) {
      scene.surfaces.push_back(std::move(s));
    }
  }
  return scene;
}

// The POIs a frame shows (pixels at the pixel centres, after occlusion), and where each person it
// shows stands at time t, so that a point made on them can be scored against them rather than
// the wall behind. One pass over the frame's surfaces.
Simulation::Visible Simulation::VisibleIn(const sim::Rendering& r, const sim::Scene& scene,
                                          double t) const {
  std::map<std::string, int> counts;
  std::vector<bool> seen(people_.size() + 1, false);  // by person label
  for (int y = 0; y < r.surface_ids.rows; ++y) {
    const auto* row = r.surface_ids.ptr<uint16_t>(y);
    for (int x = 0; x < r.surface_ids.cols; ++x) {
      if (row[x] == 0) continue;
      const sim::Surface& surface = scene.surfaces[row[x] - 1u];
      if (surface.label > 0 && static_cast<size_t>(surface.label) < seen.size()) {
        seen[static_cast<size_t>(surface.label)] = true;
      } else if (surface.name.rfind("poi:", 0) == 0) {
        ++counts[surface.name.substr(4)];
      }
    }
  }
  Visible out;
  for (const auto& [id, pixels] : counts) out.pois.push_back({{"id", id}, {"pixels", pixels}});
  for (const sim::Person& p : people_) {
    const auto label = static_cast<size_t>(p.label);
    if (label >= seen.size() || !seen[label]) continue;
    Eigen::Vector2d direction;
    const Eigen::Vector2d at = sim::PersonPosition(p, t, &direction);
    out.people.push_back({{"label", p.label},
                          {"position", {at.x(), at.y()}},
                          {"direction", {direction.x(), direction.y()}},
                          {"height_m", p.height_m},
                          {"width_m", p.width_m}});
  }
  return out;
}

void Simulation::RenderCameras(json& manifest) {
  json cameras = json::object();
  sim::RenderOptions options;
  options.samples_per_axis = spec_.samples_per_axis;
  for (size_t c = 0; c < b_->cameras().size(); ++c) {
    const Camera& cam = b_->cameras()[c];
    if (cam.floor != floor_) continue;
    if (!cam.cam_from_floor) {
      warnings_.push_back("camera \"" + cam.id + "\" has no rotation: no footage rendered");
      continue;
    }
    const double fps = spec_.camera_fps > 0 ? spec_.camera_fps : cam.fps;
    const size_t count = static_cast<size_t>(std::floor(duration_ * fps)) + 1;
    const fs::path dir = fs::path(out_) / "cameras" / cam.id;
    fs::create_directories(dir);
    if (!people_.empty()) fs::create_directories(fs::path(out_) / "truth" / "masks" / cam.id);
    std::ofstream(dir / "intrinsics.json")
        << config::IntrinsicsJson(cam.intrinsics).dump(2) << "\n";
    ParallelFor(count, jobs_, [&](size_t i) {
      const double t = static_cast<double>(i) / fps;
      const size_t day = DayAt(t);
      const sim::Scene scene = SceneAt(t, day);
      const sim::Rendering r = sim::Render(scene, cam.intrinsics, *cam.cam_from_floor, options);
      sim::CameraResponse response = spec_.camera_response;
      response.exposure *= spec_.days[day].exposure;
      const cv::Mat img =
          sim::Develop(r.linear, response, Mix(seed_, cam.id + "#" + std::to_string(i)));
      if (!cv::imwrite((dir / FrameName(i, "png")).string(), img)) {
        throw std::runtime_error("cannot write " + (dir / FrameName(i, "png")).string());
      }
      if (!people_.empty()) {
        cv::imwrite((fs::path(out_) / "truth" / "masks" / cam.id / FrameName(i, "png")).string(),
                    r.labels);
      }
    });
    cameras[cam.id] = {{"frames", "cameras/" + cam.id + "/%05d.png"},
                       {"count", count},
                       {"fps", fps},
                       {"intrinsics", "cameras/" + cam.id + "/intrinsics.json"}};
    std::cerr << "sim: camera " << cam.id << ": " << count << " frames\n";
  }
  manifest["cameras"] = std::move(cameras);
}

// The phone's attitude with frame `frame` (its gyroscope's orientation, ref_from_cam, as a game
// rotation vector gives it): the true rotation, read up to attitude_lag_s before the frame,
// turned about the vertical by a heading that starts anywhere and drifts at a rate drawn per
// walk, with white noise on each axis.
Eigen::Quaterniond Simulation::Attitude(size_t frame, std::mt19937_64& rng) const {
  const Frame& f = frames_[frame];
  const Sequence& s = sequences_[f.sequence];
  std::mt19937_64 walk_rng(Mix(seed_, "attitude#" + s.spec->id));
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double heading0 = M_PI * unit(walk_rng);
  const double drift = spec_.attitude_drift_deg_s * unit(walk_rng) * M_PI / 180.0;
  Eigen::Quaterniond floor_from_cam(f.pose.cam_from_floor.rotation.transpose());
  if (frame > s.first_frame && spec_.attitude_lag_s > 0) {
    const Frame& before = frames_[frame - 1];
    const double dt = f.pose.t - before.pose.t;
    if (dt > 0) {
      const double lag = std::uniform_real_distribution<double>(0.0, spec_.attitude_lag_s)(rng);
      const Eigen::Quaterniond earlier(before.pose.cam_from_floor.rotation.transpose());
      floor_from_cam = earlier.slerp(std::max(0.0, 1.0 - lag / dt), floor_from_cam);
    }
  }
  std::normal_distribution<double> noise(0.0, spec_.attitude_noise_deg * M_PI / 180.0);
  const Eigen::Vector3d wobble(noise(rng), noise(rng), noise(rng));
  const Eigen::Quaterniond noisy =
      wobble.norm() > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(wobble.norm(), wobble.normalized()))
                        : Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond heading(Eigen::AngleAxisd(
      heading0 + drift * (f.pose.t - frames_[s.first_frame].pose.t), Eigen::Vector3d::UnitZ()));
  return (heading * noisy * floor_from_cam).normalized();
}

// The pedometer's count with each frame of a walk (ScenarioSpec: its misses, jitter, latency
// and false steps): a step at each multiple of the walker's step length walked.
std::vector<int> Simulation::StepCounts(const Sequence& s) const {
  std::vector<int> counts(s.frames, 0);
  if (s.spec->kind != config::SequenceSpec::Kind::kWalk || s.frames == 0) return counts;
  const double step_m = s.spec->walk.speed_mps / sim::StepHz(s.spec->walk);
  std::mt19937_64 rng(Mix(seed_, "steps#" + s.spec->id));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> jitter(0.0, spec_.step_jitter_s);
  std::vector<double> counted_at;
  int next = 1;
  for (size_t i = 1; i < s.frames; ++i) {
    const sim::PhonePose& a = frames_[s.first_frame + i - 1].pose;
    const sim::PhonePose& b = frames_[s.first_frame + i].pose;
    if (b.distance_m > a.distance_m) {
      for (; next * step_m <= b.distance_m; ++next) {
        const double at =
            a.t + (b.t - a.t) * (next * step_m - a.distance_m) / (b.distance_m - a.distance_m);
        if (unit(rng) >= spec_.step_miss_share) {
          counted_at.push_back(at + jitter(rng) + spec_.step_latency_s * unit(rng));
        }
      }
    } else if (unit(rng) < spec_.false_steps_per_s * (b.t - a.t)) {
      counted_at.push_back(b.t + spec_.step_latency_s * unit(rng));
    }
  }
  std::sort(counted_at.begin(), counted_at.end());
  size_t k = 0;
  for (size_t i = 0; i < s.frames; ++i) {
    while (k < counted_at.size() && counted_at[k] <= frames_[s.first_frame + i].pose.t) ++k;
    counts[i] = static_cast<int>(k);
  }
  return counts;
}

// What the phone's sensors report with each frame, one sensors.jsonl per sequence: the
// accelerometer's gravity, the gyroscope's attitude, the pedometer's count (walks).
void Simulation::WriteSensors() const {
  for (const Sequence& s : sequences_) {
    const std::vector<int> steps = StepCounts(s);
    fs::create_directories(fs::path(out_) / "phone" / s.spec->id);
    std::ofstream out(fs::path(out_) / "phone" / s.spec->id / "sensors.jsonl");
    for (size_t j = 0; j < s.frames; ++j) {
      const size_t i = s.first_frame + j;
      const Frame& f = frames_[i];
      // The phone's accelerometer: the direction gravity pulls, in the phone camera's axes.
      std::mt19937_64 rng(Mix(seed_, "gravity#" + s.spec->id + "#" + std::to_string(f.index)));
      std::normal_distribution<double> noise(0.0, spec_.gravity_noise);
      const Eigen::Vector3d g = f.pose.cam_from_floor.rotation * Eigen::Vector3d(0, 0, -9.81) +
                                Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      const Eigen::Quaterniond ref_from_cam = Attitude(i, rng);
      json line = {
          {"frame", f.index},
          {"t", f.pose.t},
          {"gravity", {g.x(), g.y(), g.z()}},
          {"attitude", {ref_from_cam.w(), ref_from_cam.x(), ref_from_cam.y(), ref_from_cam.z()}}};
      if (s.spec->kind == config::SequenceSpec::Kind::kWalk) line["steps"] = steps[j];
      out << line.dump() << "\n";
    }
  }
}

void Simulation::RenderPhone(json& manifest) {
  fs::create_directories(fs::path(out_) / "phone");
  fs::create_directories(fs::path(out_) / "truth");
  std::ofstream(fs::path(out_) / "phone" / "intrinsics.json")
      << config::IntrinsicsJson(spec_.phone).dump(2) << "\n";
  for (const Sequence& s : sequences_) {
    fs::create_directories(fs::path(out_) / "phone" / s.spec->id);
    if (!people_.empty()) fs::create_directories(fs::path(out_) / "truth" / "masks" / s.spec->id);
  }
  sim::RenderOptions options;
  options.samples_per_axis = spec_.samples_per_axis;
  std::vector<json> truth(frames_.size());
  std::atomic<size_t> done{0};
  ParallelFor(frames_.size(), jobs_, [&](size_t i) {
    const Frame& f = frames_[i];
    const Sequence& s = sequences_[f.sequence];
    const sim::Scene scene = SceneAt(f.t, s.spec->day);
    const sim::Rendering r = sim::Render(scene, spec_.phone, f.pose.cam_from_floor, options);
    sim::CameraResponse response = spec_.phone_response;
    response.exposure *= spec_.days[s.spec->day].exposure;
    response.motion_blur_px = std::max(response.motion_blur_px, f.blur.norm());
    response.motion_blur_angle_deg = std::atan2(f.blur.y(), f.blur.x()) * 180.0 / M_PI;
    const cv::Mat img =
        sim::Develop(r.linear, response, Mix(seed_, s.spec->id + "#" + std::to_string(f.index)));
    const std::string file = "phone/" + s.spec->id + "/" + FrameName(f.index, "jpg");
    if (!cv::imwrite((fs::path(out_) / file).string(), img,
                     {cv::IMWRITE_JPEG_QUALITY, spec_.jpeg_quality})) {
      throw std::runtime_error("cannot write " + file);
    }
    json camera_frames = json::object();
    for (const Camera& cam : b_->cameras()) {
      if (cam.floor != floor_ || !cam.cam_from_floor) continue;
      const double fps = spec_.camera_fps > 0 ? spec_.camera_fps : cam.fps;
      camera_frames[cam.id] = static_cast<size_t>(std::floor(f.t * fps + 1e-9));
    }
    const auto area = b_->AreaAt(floor_, f.pose.position_in_floor.head<2>());
    Visible visible = VisibleIn(r, scene, f.t);
    json line = {{"frame", f.index},
                 {"t", f.pose.t},
                 {"timeline_t", f.t},
                 {"file", file},
                 {"floor", b_->floors()[floor_].id},
                 {"position",
                  {f.pose.position_in_floor.x(), f.pose.position_in_floor.y(),
                   f.pose.position_in_floor.z()}},
                 {"heading_deg", f.pose.yaw_deg},
                 {"pitch_deg", f.pose.pitch_deg},
                 {"roll_deg", f.pose.roll_deg},
                 {"cam_from_floor", config::RigidJson(f.pose.cam_from_floor)},
                 {"area", area ? json(b_->areas()[*area].id) : json(nullptr)},
                 {"distance_m", f.pose.distance_m},
                 {"camera_frames", std::move(camera_frames)},
                 {"visible_pois", std::move(visible.pois)}};
    if (!people_.empty()) {
      const std::string mask = "truth/masks/" + s.spec->id + "/" + FrameName(f.index, "png");
      cv::imwrite((fs::path(out_) / mask).string(), r.labels);
      line["people_mask"] = mask;
      line["people"] = std::move(visible.people);
    }
    truth[i] = std::move(line);
    const size_t n = ++done;
    if (n % 50 == 0 || n == frames_.size()) {
      std::cerr << "sim: phone frames " << n << "/" << frames_.size() << "\n";
    }
  });
  WriteSensors();
  json sequences = json::array();
  for (const Sequence& s : sequences_) {
    const std::string id = s.spec->id;
    std::ofstream out(fs::path(out_) / "truth" / (id + ".jsonl"));
    for (size_t i = 0; i < s.frames; ++i) out << truth[s.first_frame + i].dump() << "\n";
    json entry = {{"id", id},
                  {"kind", s.spec->kind == config::SequenceSpec::Kind::kWalk ? "walk" : "pose"},
                  {"frames", "phone/" + id + "/%05d.jpg"},
                  {"count", s.frames},
                  {"fps", s.fps},
                  {"start_t", frames_[s.first_frame].t},
                  {"day", s.spec->day},
                  {"intrinsics", "phone/intrinsics.json"},
                  {"sensors", "phone/" + id + "/sensors.jsonl"},
                  {"truth", "truth/" + id + ".jsonl"}};
    if (!s.spec->to.empty()) entry["to"] = s.spec->to;
    if (s.spec->kind == config::SequenceSpec::Kind::kPose && !s.spec->poi.empty()) {
      entry["poi"] = s.spec->poi;
      entry["distance_m"] = s.spec->distance_m;
      entry["angle_deg"] = s.spec->angle_deg;
    }
    sequences.push_back(std::move(entry));
  }
  manifest["sequences"] = std::move(sequences);
}

void Simulation::WriteBuilding() {
  std::ifstream in(spec_.building_path);
  json doc = json::parse(in);
  for (auto& cam : doc["cameras"]) {
    const std::string id = cam["id"];
    if (fs::exists(fs::path(out_) / "cameras" / id)) {
      cam["source"] = "file:cameras/" + id + "/%05d.png";
      if (spec_.camera_fps > 0) cam["fps"] = spec_.camera_fps;  // the rate it was rendered at
    }
  }
  for (size_t i = 0; i < doc["floors"].size() && i < b_->floors().size(); ++i) {
    if (b_->floors()[i].image) {
      doc["floors"][i]["image"]["path"] = fs::absolute(b_->floors()[i].image->path).string();
    }
  }
  std::ofstream(fs::path(out_) / "building.json") << doc.dump(1) << "\n";
}

int Simulation::Run(std::ostream& report) {
  fs::create_directories(out_);
  BuildStyle();
  LayOutTimeline();
  json manifest = {{"format", "camnav.sim/1"},    {"renderer", kRendererVersion},
                   {"sensors", kSensorsVersion},  {"scenario", fs::absolute(spec_.path).string()},
                   {"name", spec_.name},          {"seed", seed_},
                   {"building", "building.json"}, {"floor", b_->floors()[floor_].id},
                   {"duration_s", duration_},     {"people", people_.size()}};
  RenderCameras(manifest);
  RenderPhone(manifest);
  WriteBuilding();
  manifest["warnings"] = warnings_;
  std::ofstream(fs::path(out_) / "manifest.json") << manifest.dump(2) << "\n";
  for (const auto& w : warnings_) std::cerr << "sim: warning: " << w << "\n";
  report << "wrote " << out_ << ": " << frames_.size() << " phone frames in " << sequences_.size()
         << " sequences, " << manifest["cameras"].size() << " cameras over " << duration_ << " s\n";
  return kOk;
}

int Simulation::RunSensors(const fs::path& manifest_path, std::ostream& report) {
  LayOutTimeline();
  std::ifstream in(manifest_path);
  json manifest = json::parse(in, nullptr, false);
  if (manifest.is_discarded()) throw std::runtime_error("cannot read " + manifest_path.string());
  WriteSensors();
  manifest["sensors"] = kSensorsVersion;
  std::ofstream(manifest_path) << manifest.dump(2) << "\n";
  report << "wrote the sensor readings of " << frames_.size() << " phone frames in " << out_
         << "\n";
  return kOk;
}

}  // namespace

int RunSim(const std::string& scenario_path, const std::string& out, std::optional<uint64_t> seed,
           int jobs, std::ostream& report, bool sensors_only) {
  const auto loaded = config::LoadScenarioFile(scenario_path);
  for (const auto& w : loaded.warnings) std::cerr << "warning: " << w.ToString() << "\n";
  if (!loaded.scenario) {
    std::cerr << scenario_path << ": " << loaded.errors.size() << " problem(s)\n";
    for (const auto& e : loaded.errors) std::cerr << "error: " << e.ToString() << "\n";
    return kBadInput;
  }
  const config::ScenarioSpec& spec = *loaded.scenario;
  config::LoadOptions options;
  options.check_files = false;
  const auto building = config::LoadBuildingFile(spec.building_path, options);
  if (!building.ok()) {
    std::cerr << spec.building_path << ": not a valid building file (run camnav check)\n";
    for (const auto& e : building.errors) std::cerr << "error: " << e.ToString() << "\n";
    return kBadInput;
  }
  const Building& b = *building.building;
  const auto floor = spec.floor.empty() ? std::optional<size_t>(0) : b.FindFloor(spec.floor);
  if (!floor) {
    std::cerr << scenario_path << ": /floor: unknown floor \"" << spec.floor << "\"\n";
    return kBadInput;
  }
  for (const auto& seq : spec.sequences) {
    if (!seq.poi.empty() && !b.FindPoi(seq.poi)) {
      std::cerr << scenario_path << ": pose \"" << seq.id << "\": unknown POI \"" << seq.poi
                << "\"\n";
      return kBadInput;
    }
    if (!seq.look_at.empty() && !b.FindPoi(seq.look_at)) {
      std::cerr << scenario_path << ": walk \"" << seq.id << "\": look_at: unknown POI \""
                << seq.look_at << "\"\n";
      return kBadInput;
    }
  }
  Simulation sim(spec, building.building, *floor, seed.value_or(spec.seed), out, jobs);
  if (sensors_only) return sim.RunSensors(fs::path(out) / "manifest.json", report);
  return sim.Run(report);
}

void AddSimCommand(CLI::App& app, CommandContext& context) {
  auto* cmd = app.add_subcommand("sim", "Render a scenario: camera footage, phone frames, truth");
  struct Args {
    std::string scenario, out;
    std::optional<uint64_t> seed;
    int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--scenario", args->scenario, "*.scenario.json file")->required();
  cmd->add_option("--out", args->out, "Output folder (created)")->required();
  cmd->add_option("--seed", args->seed, "Random seed (default: the scenario's)");
  cmd->add_option("--jobs", args->jobs, "Threads to render with")->check(CLI::Range(1, 64));
  cmd->callback([&context, args] {
    context.exit_code = RunSim(args->scenario, args->out, args->seed, args->jobs, std::cout);
  });
}

}  // namespace camnav::tools
