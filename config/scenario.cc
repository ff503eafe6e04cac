#include "config/scenario.h"

#include <filesystem>

#include "config/json_reader.h"

namespace camnav::config {
namespace {

namespace fs = std::filesystem;

class ScenarioReader : public JsonReader {
 public:
  explicit ScenarioReader(std::string base_dir) : base_dir_(std::move(base_dir)) {}

  // A texture file: "opencv:NAME" from Debian's opencv-doc, or a path relative to the scenario.
  std::optional<std::string> TextureFile(const json& v, const std::string& path) {
    if (!v.is_string() || v.get<std::string>().empty()) {
      Error(path, "must be a file name (\"opencv:NAME\" or a path)");
      return std::nullopt;
    }
    const std::string s = v.get<std::string>();
    fs::path file =
        s.rfind("opencv:", 0) == 0 ? fs::path(kOpenCvSampleDir) / s.substr(7) : fs::path(s);
    if (file.is_relative()) file = fs::path(base_dir_) / file;
    file = file.lexically_normal();
    if (!fs::is_regular_file(file)) {
      Error(path, "file not found: " + file.string() +
                      (s.rfind("opencv:", 0) == 0 ? " (install the opencv-doc package)" : ""));
      return std::nullopt;
    }
    return file.string();
  }

  std::vector<std::string> TextureList(const json& j, const std::string& path,
                                       std::string_view key) {
    std::vector<std::string> out;
    const json* v = Member(j, path, key, false);
    if (v == nullptr) return out;
    if (!v->is_array()) {
      Error(Child(path, key), "must be an array of file names");
      return out;
    }
    for (size_t i = 0; i < v->size(); ++i) {
      if (auto f = TextureFile((*v)[i], Child(Child(path, key), i))) out.push_back(*f);
    }
    return out;
  }

  const std::string& base_dir() const { return base_dir_; }

 private:
  std::string base_dir_;
};

void ReadResponse(ScenarioReader& r, const json& j, const std::string& path,
                  sim::CameraResponse& out) {
  if (!r.Object(j, path, {"exposure", "gamma", "noise_sigma", "motion_blur_px"})) return;
  if (auto v = r.Number(j, path, "exposure", false, JsonReader::PositiveAtMost(16))) {
    out.exposure = *v;
  }
  if (auto v = r.Number(j, path, "gamma", false, JsonReader::PositiveAtMost(5))) out.gamma = *v;
  if (auto v = r.Number(j, path, "noise_sigma", false, JsonReader::Between(0, 64))) {
    out.noise_sigma = *v;
  }
  if (auto v = r.Number(j, path, "motion_blur_px", false, JsonReader::Between(0, 100))) {
    out.motion_blur_px = *v;
  }
}

void ReadTextures(ScenarioReader& r, const json& root, ScenarioSpec& s) {
  const json* t = r.Member(root, "", "textures", false);
  if (t == nullptr) return;
  const std::string path = "/textures";
  if (!r.Object(*t, path, {"wall", "floor", "ceiling", "pois", "posters", "people"})) return;
  for (auto [key, out] : {std::pair{"wall", &s.wall_texture}, std::pair{"floor", &s.floor_texture},
                          std::pair{"ceiling", &s.ceiling_texture}}) {
    if (const json* v = r.Member(*t, path, key, false)) {
      if (auto f = r.TextureFile(*v, Child(path, key))) *out = *f;
    }
  }
  if (const json* pois = r.Member(*t, path, "pois", false)) {
    if (!pois->is_object()) {
      r.Error(Child(path, "pois"), "must map POI ids to texture files");
    } else {
      for (const auto& [id, v] : pois->items()) {
        if (auto f = r.TextureFile(v, Child(Child(path, "pois"), id))) s.poi_textures[id] = *f;
      }
    }
  }
  s.poster_textures = r.TextureList(*t, path, "posters");
  s.people_textures = r.TextureList(*t, path, "people");
}

void ReadDays(ScenarioReader& r, const json& root, ScenarioSpec& s) {
  const json* days = r.Member(root, "", "days", false);
  if (days == nullptr) return;
  if (!days->is_array() || days->empty()) {
    r.Error("/days", "must be a non-empty array of lighting conditions");
    return;
  }
  s.days.clear();
  for (size_t i = 0; i < days->size(); ++i) {
    const json& d = (*days)[i];
    const std::string path = Child("/days", i);
    DaySpec day;
    if (r.Object(d, path, {"ambient", "light_scale", "tint", "exposure"})) {
      if (auto v = r.Number(d, path, "ambient", false, JsonReader::Between(0, 4))) day.ambient = *v;
      if (auto v = r.Number(d, path, "light_scale", false, JsonReader::Between(0, 8))) {
        day.light_scale = *v;
      }
      if (auto v = r.Number(d, path, "exposure", false, JsonReader::PositiveAtMost(16))) {
        day.exposure = *v;
      }
      if (auto v = r.VectorMember<3>(d, path, "tint", false)) day.tint = v->cast<float>();
    }
    s.days.push_back(day);
  }
}

void ReadSequence(ScenarioReader& r, const json& q, const std::string& path, bool is_walk,
                  const ScenarioSpec& s, std::vector<SequenceSpec>& out) {
  SequenceSpec seq;
  seq.kind = is_walk ? SequenceSpec::Kind::kWalk : SequenceSpec::Kind::kPose;
  if (is_walk) {
    if (!r.Object(q, path,
                  {"id", "waypoints", "speed_mps", "fps", "height_m", "pitch_deg", "shake_deg",
                   "bob_m", "day", "to", "look_at", "look_s"})) {
      return;
    }
  } else if (!r.Object(q, path,
                       {"id", "position", "yaw_deg", "pitch_deg", "roll_deg", "poi", "distance_m",
                        "angle_deg", "height_m", "day"})) {
    return;
  }
  const auto id = r.Id(q, path, "id", true);
  if (auto day = r.Integer(q, path, "day", false, 0, 1000)) {
    seq.day = static_cast<size_t>(*day);
    if (seq.day >= s.days.size()) {
      r.Error(Child(path, "day"), "there are only " + std::to_string(s.days.size()) + " days");
    }
  }
  if (is_walk) {
    sim::PhoneWalk& w = seq.walk;
    if (const json* wp = r.Member(q, path, "waypoints", true)) {
      if (auto pts = r.Points(*wp, Child(path, "waypoints"), 2)) w.waypoints = *pts;
    }
    if (auto v = r.Number(q, path, "speed_mps", false, JsonReader::PositiveAtMost(5))) {
      w.speed_mps = *v;
    }
    if (auto v = r.Number(q, path, "fps", false, JsonReader::PositiveAtMost(60))) w.fps = *v;
    if (auto v = r.Number(q, path, "height_m", false, JsonReader::PositiveAtMost(3))) {
      w.height_m = *v;
    }
    if (auto v = r.Number(q, path, "pitch_deg", false, JsonReader::Between(-80, 80))) {
      w.pitch_deg = *v;
    }
    if (auto v = r.Number(q, path, "shake_deg", false, JsonReader::Between(0, 20))) {
      w.shake_deg = *v;
    }
    if (auto v = r.Number(q, path, "bob_m", false, JsonReader::Between(0, 0.2))) w.bob_m = *v;
    if (auto v = r.String(q, path, "to", false)) seq.to = *v;
    if (auto v = r.String(q, path, "look_at", false)) seq.look_at = *v;
    if (auto v = r.Number(q, path, "look_s", false, JsonReader::Between(0, 30))) {
      w.look_first_s = *v;
    }
    if (!w.waypoints.empty()) {
      if (const auto bad = w.Check()) r.Error(Child(path, "waypoints"), *bad);
    }
  } else {
    seq.position = r.VectorMember<3>(q, path, "position", false);
    if (auto v = r.String(q, path, "poi", false)) seq.poi = *v;
    if (seq.position.has_value() == !seq.poi.empty()) {
      r.Error(path, "give either position (with yaw_deg, pitch_deg, roll_deg) or poi");
    }
    if (auto v = r.Number(q, path, "yaw_deg", false, JsonReader::Between(-360, 360))) {
      seq.yaw_deg = *v;
    }
    if (auto v = r.Number(q, path, "pitch_deg", false, JsonReader::Between(-90, 90))) {
      seq.pitch_deg = *v;
    }
    if (auto v = r.Number(q, path, "roll_deg", false, JsonReader::Between(-180, 180))) {
      seq.roll_deg = *v;
    }
    if (auto v = r.Number(q, path, "distance_m", false, JsonReader::PositiveAtMost(100))) {
      seq.distance_m = *v;
    }
    if (auto v = r.Number(q, path, "angle_deg", false, JsonReader::Between(-89, 89))) {
      seq.angle_deg = *v;
    }
    if (auto v = r.Number(q, path, "height_m", false, JsonReader::PositiveAtMost(3))) {
      seq.height_m = *v;
    }
  }
  if (!id) return;
  seq.id = *id;
  out.push_back(std::move(seq));
}

}  // namespace

ScenarioLoad LoadScenarioFile(const std::string& file) {
  ScenarioLoad result;
  std::string text;
  if (!ReadTextFile(file, size_t{4} << 20, text, result.errors)) return result;
  const auto parsed = ParseJson(text, size_t{4} << 20, 32, result.errors);
  if (!parsed) return result;
  const json& root = *parsed;
  std::string base = fs::path(file).parent_path().string();
  if (base.empty()) base = ".";
  ScenarioReader r(base);
  ScenarioSpec s;
  s.path = file;
  if (r.Object(root, "",
               {"format", "name", "building", "floor", "seed", "textures", "posters", "people",
                "phone", "cameras", "render", "days", "walks", "poses"})) {
    if (const auto format = r.String(root, "", "format", true);
        format && *format != "camnav.scenario/1") {
      r.Error("/format", "must be \"camnav.scenario/1\", not \"" + *format + "\"");
    }
    s.name = r.String(root, "", "name", false).value_or(fs::path(file).stem().string());
    if (const auto b = r.String(root, "", "building", true)) {
      fs::path p(*b);
      if (p.is_relative()) p = fs::path(base) / p;
      s.building_path = p.lexically_normal().string();
      if (!fs::is_regular_file(s.building_path)) {
        r.Error("/building", "file not found: " + s.building_path);
      }
    }
    s.floor = r.String(root, "", "floor", false).value_or("");
    if (const json* seed = r.Member(root, "", "seed", false)) {
      if (!seed->is_number_unsigned() &&
          !(seed->is_number_integer() && seed->get<int64_t>() >= 0)) {
        r.Error("/seed", "must be a whole number >= 0");
      } else {
        s.seed = seed->get<uint64_t>();
      }
    }
    ReadTextures(r, root, s);
    if (auto v = r.Integer(root, "", "posters", false, 0, 200)) s.posters = *v;
    if (const json* people = r.Member(root, "", "people", false)) {
      if (r.Object(*people, "/people", {"count", "speed_mps"})) {
        if (auto v = r.Integer(*people, "/people", "count", false, 0, 100)) s.people = *v;
        if (auto v =
                r.Number(*people, "/people", "speed_mps", false, JsonReader::PositiveAtMost(3))) {
          s.people_speed_mps = *v;
        }
      }
    }
    const json* phone = r.Member(root, "", "phone", true);
    if (phone != nullptr &&
        r.Object(*phone, "/phone",
                 {"intrinsics", "response", "jpeg_quality", "exposure_time_s", "gravity_noise",
                  "attitude_noise_deg", "attitude_drift_deg_s", "attitude_lag_s", "step_miss_share",
                  "step_jitter_s", "step_latency_s", "false_steps_per_s"})) {
      if (const json* k = r.Member(*phone, "/phone", "intrinsics", true)) {
        if (auto intrinsics = ReadIntrinsics(r, *k, "/phone/intrinsics")) s.phone = *intrinsics;
      }
      if (const json* resp = r.Member(*phone, "/phone", "response", false)) {
        ReadResponse(r, *resp, "/phone/response", s.phone_response);
      }
      if (auto v = r.Integer(*phone, "/phone", "jpeg_quality", false, 1, 100)) s.jpeg_quality = *v;
      if (auto v =
              r.Number(*phone, "/phone", "exposure_time_s", false, JsonReader::Between(0, 0.1))) {
        s.exposure_time_s = *v;
      }
      if (auto v = r.Number(*phone, "/phone", "gravity_noise", false, JsonReader::Between(0, 5))) {
        s.gravity_noise = *v;
      }
      if (auto v =
              r.Number(*phone, "/phone", "attitude_noise_deg", false, JsonReader::Between(0, 10))) {
        s.attitude_noise_deg = *v;
      }
      if (auto v = r.Number(*phone, "/phone", "attitude_drift_deg_s", false,
                            JsonReader::Between(0, 10))) {
        s.attitude_drift_deg_s = *v;
      }
      if (auto v =
              r.Number(*phone, "/phone", "attitude_lag_s", false, JsonReader::Between(0, 0.2))) {
        s.attitude_lag_s = *v;
      }
      if (auto v =
              r.Number(*phone, "/phone", "step_miss_share", false, JsonReader::Between(0, 0.5))) {
        s.step_miss_share = *v;
      }
      if (auto v =
              r.Number(*phone, "/phone", "step_jitter_s", false, JsonReader::Between(0, 0.5))) {
        s.step_jitter_s = *v;
      }
      if (auto v = r.Number(*phone, "/phone", "step_latency_s", false, JsonReader::Between(0, 2))) {
        s.step_latency_s = *v;
      }
      if (auto v =
              r.Number(*phone, "/phone", "false_steps_per_s", false, JsonReader::Between(0, 5))) {
        s.false_steps_per_s = *v;
      }
    }
    if (const json* cams = r.Member(root, "", "cameras", false)) {
      if (r.Object(*cams, "/cameras", {"fps", "response"})) {
        if (auto v = r.Number(*cams, "/cameras", "fps", false, JsonReader::PositiveAtMost(30))) {
          s.camera_fps = *v;
        }
        if (const json* resp = r.Member(*cams, "/cameras", "response", false)) {
          ReadResponse(r, *resp, "/cameras/response", s.camera_response);
        }
      }
    }
    if (const json* render = r.Member(root, "", "render", false)) {
      if (r.Object(*render, "/render", {"samples_per_axis"})) {
        if (auto v = r.Integer(*render, "/render", "samples_per_axis", false, 1, 4)) {
          s.samples_per_axis = *v;
        }
      }
    }
    ReadDays(r, root, s);
    for (const auto& [key, is_walk] : {std::pair{"walks", true}, std::pair{"poses", false}}) {
      const json* list = r.Member(root, "", key, false);
      if (list == nullptr) continue;
      const std::string path = Child("", key);
      if (!list->is_array()) {
        r.Error(path, "must be an array");
        continue;
      }
      for (size_t i = 0; i < list->size(); ++i) {
        ReadSequence(r, (*list)[i], Child(path, i), is_walk, s, s.sequences);
      }
    }
    std::set<std::string> ids;
    for (const auto& q : s.sequences) {
      if (!ids.insert(q.id).second) r.Error("", "two walks or poses are called \"" + q.id + "\"");
    }
    if (s.sequences.empty()) r.Warn("", "no walks and no poses: only camera footage is rendered");
  }
  result.errors = std::move(r.errors());
  result.warnings = std::move(r.warnings());
  if (result.errors.empty()) result.scenario = std::move(s);
  return result;
}

}  // namespace camnav::config
