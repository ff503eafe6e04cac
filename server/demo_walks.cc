#include "server/demo_walks.h"

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "config/building_json.h"
#include "config/nav_json.h"

namespace camnav::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr size_t kMaxWalks = 64;
constexpr int kMaxFrames = 100000;
constexpr size_t kMaxFileBytes = size_t{16} << 20;

std::variant<json, std::string> ReadJsonFile(const fs::path& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) return "cannot read " + path.string();
  if (size > kMaxFileBytes) return path.string() + ": larger than 16 MiB";
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  json j = json::parse(text.str(), nullptr, false);
  if (j.is_discarded()) return path.string() + ": not JSON";
  return j;
}

// One JSON object per line, each with a "gravity" and, when the walk has them, an "attitude"
// and "steps" (the fields of a WebSocket frame header): into walk.gravity, walk.attitude and
// walk.steps.
std::optional<std::string> ReadSensors(const fs::path& path, DemoWalk& walk) {
  std::ifstream in(path);
  if (!in) return "cannot read " + path.string();
  std::string line;
  int lines = 0;
  while (std::getline(in, line) && lines < walk.count) {
    if (line.empty()) continue;
    const json j = json::parse(line, nullptr, false);
    const std::string where = path.string() + ":" + std::to_string(++lines);
    if (j.is_discarded() || !j.is_object()) return where + ": not a JSON object";
    PhoneFrame read;
    if (const auto bad = config::ReadPhoneSensors(j, read)) {
      return where + ": " + bad->field + ": " + bad->message;
    }
    if (!read.gravity_in_phone) return where + ": gravity must be 3 numbers";
    const Eigen::Vector3d& g = *read.gravity_in_phone;
    walk.gravity.push_back({g.x(), g.y(), g.z()});
    if (read.attitude) {
      const Eigen::Vector4d& q = *read.attitude;
      walk.attitude.push_back({q[0], q[1], q[2], q[3]});
    }
    if (read.steps) walk.steps.push_back(*read.steps);
  }
  if (lines != walk.count) {
    return path.string() + ": " + std::to_string(lines) + " lines for " +
           std::to_string(walk.count) + " frames";
  }
  if (!walk.attitude.empty() && static_cast<int>(walk.attitude.size()) != walk.count) {
    return path.string() + ": " + std::to_string(walk.attitude.size()) +
           " lines with an attitude for " + std::to_string(walk.count) + " frames";
  }
  if (!walk.steps.empty() && static_cast<int>(walk.steps.size()) != walk.count) {
    return path.string() + ": " + std::to_string(walk.steps.size()) + " lines with steps for " +
           std::to_string(walk.count) + " frames";
  }
  return std::nullopt;
}

std::variant<DemoWalk, std::string> ReadWalk(const fs::path& dir, const json& seq,
                                             const std::string& where) {
  DemoWalk walk;
  const auto text = [&](const char* key) -> std::optional<std::string> {
    const auto it = seq.find(key);
    if (it == seq.end() || !it->is_string()) return std::nullopt;
    return it->get<std::string>();
  };
  const auto id = text("id");
  const auto frames = text("frames");
  const auto intrinsics = text("intrinsics");
  if (!id || id->empty() || id->size() > 100 ||
      id->find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.") !=
          std::string::npos) {
    return where + "/id: must be 1-100 letters, digits, '-', '_' or '.'";
  }
  walk.id = *id;
  walk.to = text("to").value_or("");
  static const std::regex kPattern("[^%]*%0[1-9]d[^%]*");
  if (!frames || !std::regex_match(*frames, kPattern) || frames->find("..") != std::string::npos) {
    return where + "/frames: must be a relative pattern with one %0Nd";
  }
  walk.frame_pattern = (dir / *frames).string();
  const auto count = seq.find("count");
  if (count == seq.end() || !count->is_number_integer() || count->get<int64_t>() < 1 ||
      count->get<int64_t>() > kMaxFrames) {
    return where + "/count: must be an integer in 1.." + std::to_string(kMaxFrames);
  }
  walk.count = count->get<int>();
  const auto fps = seq.find("fps");
  if (fps == seq.end() || !fps->is_number() || !(fps->get<double>() > 0.0) ||
      fps->get<double>() > 120.0) {
    return where + "/fps: must be a number in (0, 120]";
  }
  walk.fps = fps->get<double>();
  if (!intrinsics) return where + "/intrinsics: missing";
  auto k = ReadJsonFile(dir / *intrinsics);
  if (auto* bad = std::get_if<std::string>(&k)) return *bad;
  std::vector<config::Problem> problems;
  const auto parsed = config::IntrinsicsFromJson(std::get<json>(k), "", problems);
  if (!parsed || !problems.empty()) {
    return (dir / *intrinsics).string() + ": " +
           (problems.empty() ? std::string("not valid intrinsics")
                             : problems.front().path + " " + problems.front().message);
  }
  walk.intrinsics = *parsed;
  if (const auto sensors = text("sensors")) {
    if (auto bad = ReadSensors(dir / *sensors, walk)) return *bad;
  }
  return walk;
}

}  // namespace

const DemoWalk* DemoWalks::Find(std::string_view id) const {
  for (const DemoWalk& w : walks) {
    if (w.id == id) return &w;
  }
  return nullptr;
}

std::string DemoWalks::FramePath(const DemoWalk& walk, int index) const {
  if (index < 0 || index >= walk.count) return {};
  // The pattern was checked to hold exactly one %0Nd with 1 <= N <= 9.
  const size_t at = walk.frame_pattern.find('%');
  const size_t width = static_cast<size_t>(walk.frame_pattern[at + 2] - '0');
  std::string number = std::to_string(index);
  if (number.size() < width) number.insert(0, width - number.size(), '0');
  return walk.frame_pattern.substr(0, at) + number + walk.frame_pattern.substr(at + 4);
}

std::variant<DemoWalks, std::string> LoadDemoWalks(const std::string& dir) {
  const fs::path root(dir);
  auto manifest = ReadJsonFile(root / "manifest.json");
  if (auto* bad = std::get_if<std::string>(&manifest)) return *bad;
  const json& m = std::get<json>(manifest);
  const std::string where = (root / "manifest.json").string() + ": ";
  if (!m.is_object() || m.value("format", "") != "camnav.sim/1") {
    return where + "not a camnav.sim/1 manifest (the output of camnav sim)";
  }
  DemoWalks out;
  if (const auto b = m.find("building"); b != m.end() && b->is_string()) {
    auto building = ReadJsonFile(root / b->get<std::string>());
    if (auto* bad = std::get_if<std::string>(&building)) return *bad;
    out.building_id = std::get<json>(building).value("id", "");
  }
  const auto seqs = m.find("sequences");
  if (seqs == m.end() || !seqs->is_array()) return where + "/sequences: must be an array";
  for (size_t i = 0; i < seqs->size(); ++i) {
    const json& seq = (*seqs)[i];
    if (!seq.is_object()) return where + "/sequences/" + std::to_string(i) + ": not an object";
    if (seq.value("kind", "") != "walk") continue;
    if (out.walks.size() == kMaxWalks) {
      return where + "more than " + std::to_string(kMaxWalks) + " walks";
    }
    auto walk = ReadWalk(root, seq, where + "/sequences/" + std::to_string(i));
    if (auto* bad = std::get_if<std::string>(&walk)) return *bad;
    out.walks.push_back(std::move(std::get<DemoWalk>(walk)));
  }
  if (out.walks.empty()) return where + "no walks";
  return out;
}

json DemoWalksJson(const DemoWalks& demo) {
  json walks = json::array();
  for (const DemoWalk& w : demo.walks) {
    json gravity = json::array();
    for (const auto& g : w.gravity) gravity.push_back({g[0], g[1], g[2]});
    json attitude = json::array();
    for (const auto& q : w.attitude) attitude.push_back({q[0], q[1], q[2], q[3]});
    walks.push_back({{"id", w.id},
                     {"to", w.to},
                     {"fps", w.fps},
                     {"frames", w.count},
                     {"intrinsics", config::IntrinsicsJson(w.intrinsics)},
                     {"gravity", w.gravity.empty() ? json(nullptr) : gravity},
                     {"attitude", w.attitude.empty() ? json(nullptr) : attitude},
                     {"steps", w.steps.empty() ? json(nullptr) : json(w.steps)}});
  }
  return {{"building", demo.building_id}, {"walks", walks}};
}

}  // namespace camnav::server
