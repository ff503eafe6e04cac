// Tracking speed: the rendered walks of a camnav sim output run through the navigation session
// (the code of camnav replay and the daemon), one thread, timed per frame: the odometry's own
// work, a frame's whole path (features, localization, odometry) and the map upkeep that runs
// after each update. The baseline, in the same run: the same session with the odometry off
// (features and localization only), so the ratio is what tracking adds to a frame; and for the
// map upkeep, the odometry without the floor's scale (TrackerOptions::floor_sigma_m = 0).
// Run: scripts/bench-track (renders the demo building's walks first), or
//      build/bin/camnav_bench_track DIR [REPEATS]
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bench/sim_output.h"
#include "config/building_loader.h"
#include "config/nav_json.h"
#include "core/locate/camera_frame.h"
#include "core/nav/session.h"
#include "core/route/route.h"

namespace {

namespace fs = std::filesystem;
using namespace camnav;

struct WalkFrame {
  PhoneFrame phone;  // the image, its time and the sensors' readings, as a session gets them
  std::map<size_t, size_t> camera_frame;  // camera -> index of its footage frame at that moment
};

struct Walk {
  std::string id;
  std::string to;
  std::vector<WalkFrame> frames;
};

using bench::Percentile;

double Over(const std::vector<double>& v, double ms) {
  if (v.empty()) return 0.0;
  return 100.0 *
         static_cast<double>(std::count_if(v.begin(), v.end(), [&](double t) { return t > ms; })) /
         static_cast<double>(v.size());
}

struct Times {
  std::vector<double> track, frame, upkeep;
  std::vector<double> features, locate;  // per frame, the session's two other stages
  std::vector<double> tracked_frame;     // the whole path of the frames the odometry placed
  int located = 0;                       // frames that tried the cameras
  int placed_by_odometry = 0;
};

// One pass of every walk through a session; odometry on or off, with or without the floor's
// scale.
Times RunWalks(const std::shared_ptr<const Building>& b, const std::shared_ptr<const RouteGraph>& g,
               const Intrinsics& k, const std::vector<Walk>& walks, const fs::path& dir,
               bool odometry, bool floor_scale = true) {
  Times out;
  SessionOptions options;
  options.odometry = odometry;
  if (!floor_scale) options.tracker.floor_sigma_m = 0.0;
  for (const Walk& w : walks) {
    Session session(b, g, k, options);
    if (!w.to.empty()) session.SetDestination(w.to);
    std::map<size_t, std::pair<size_t, CameraFrameFeatures>> prepared;  // camera -> (index, it)
    for (const WalkFrame& f : w.frames) {
      FrameRefs refs;
      for (const auto& [cam, index] : f.camera_frame) {
        auto it = prepared.find(cam);
        if (it == prepared.end() || it->second.first != index) {
          char name[32];
          std::snprintf(name, sizeof name, "%05zu.png", index);
          const cv::Mat img = cv::imread((dir / "cameras" / b->cameras()[cam].id / name).string(),
                                         cv::IMREAD_GRAYSCALE);
          prepared[cam] = {index,
                           PrepareCameraFrame(*b, cam, img, options.locate, {options.method})};
        }
        refs.push_back(&prepared[cam].second);
      }
      const NavUpdate u = session.Process(f.phone, refs);
      out.frame.push_back(u.features_ms + u.locate_ms + u.track_ms);
      out.features.push_back(u.features_ms);
      out.locate.push_back(u.locate_ms);
      if (u.fix) ++out.located;
      if (u.source == "vo" || u.source == "relocalized") {
        out.track.push_back(u.track_ms);
        out.tracked_frame.push_back(out.frame.back());
        ++out.placed_by_odometry;
      }
      const MaintenanceStats m = session.Maintain();
      if (m.ms > 0) out.upkeep.push_back(m.ms);
    }
  }
  return out;
}

int Run(const fs::path& dir, int repeats) {
  const auto sim = bench::LoadSimOutput(dir);
  if (!sim) return 2;
  const auto b = sim->building;
  const auto graph = std::make_shared<const RouteGraph>(*b);
  const Intrinsics* k = &sim->phone;
  const nlohmann::json& manifest = sim->manifest;
  std::vector<Walk> walks;
  size_t total = 0;
  for (const auto& seq : manifest["sequences"]) {
    if (seq["kind"] != "walk") continue;
    Walk w;
    w.id = seq["id"];
    w.to = seq.value("to", "");
    // Which camera frame goes with each phone frame is read from the truth; nothing is scored.
    std::ifstream tf(dir / seq["truth"].get<std::string>());
    std::ifstream sf(dir / seq["sensors"].get<std::string>());
    std::string tl, sl;
    while (std::getline(tf, tl) && std::getline(sf, sl)) {
      const auto truth = nlohmann::json::parse(tl);
      const auto sensors = nlohmann::json::parse(sl);
      WalkFrame f;
      f.phone.image = cv::imread((dir / truth["file"].get<std::string>()).string());
      f.phone.t_s = sensors["t"].get<double>();
      if (const auto bad = config::ReadPhoneSensors(sensors, f.phone)) {
        std::cerr << seq["sensors"].get<std::string>() << ": " << bad->field << ": " << bad->message
                  << "\n";
        return 2;
      }
      for (const auto& [cam_id, index] : truth["camera_frames"].items()) {
        if (const auto cam = b->FindCamera(cam_id)) f.camera_frame[*cam] = index.get<size_t>();
      }
      w.frames.push_back(std::move(f));
    }
    total += w.frames.size();
    walks.push_back(std::move(w));
  }
  if (walks.empty()) {
    std::cerr << dir.string() << ": no walks\n";
    return 2;
  }
  cv::setNumThreads(1);
  std::printf("%zu walks, %zu phone frames %dx%d, %d repeats, one thread\n", walks.size(), total,
              k->width, k->height, repeats);
  Times base, vo, no_floor;
  for (int r = 0; r < repeats; ++r) {
    // Which run comes first rotates, so that none always gets a warmer machine.
    Times tb, tv, tn;
    for (int i = 0; i < 3; ++i) {
      switch ((r + i) % 3) {
        case 0:
          tb = RunWalks(b, graph, *k, walks, dir, false);
          break;
        case 1:
          tv = RunWalks(b, graph, *k, walks, dir, true);
          break;
        default:
          tn = RunWalks(b, graph, *k, walks, dir, true, false);
          break;
      }
    }
    no_floor.upkeep.insert(no_floor.upkeep.end(), tn.upkeep.begin(), tn.upkeep.end());
    base.frame.insert(base.frame.end(), tb.frame.begin(), tb.frame.end());
    vo.frame.insert(vo.frame.end(), tv.frame.begin(), tv.frame.end());
    vo.track.insert(vo.track.end(), tv.track.begin(), tv.track.end());
    vo.features.insert(vo.features.end(), tv.features.begin(), tv.features.end());
    vo.locate.insert(vo.locate.end(), tv.locate.begin(), tv.locate.end());
    vo.upkeep.insert(vo.upkeep.end(), tv.upkeep.begin(), tv.upkeep.end());
    vo.tracked_frame.insert(vo.tracked_frame.end(), tv.tracked_frame.begin(),
                            tv.tracked_frame.end());
    vo.placed_by_odometry += tv.placed_by_odometry;
    vo.located += tv.located;
    base.located += tb.located;
  }
  const double base_median = Percentile(base.frame, 0.5);
  std::printf("%-40s %7s %9s %9s %9s %9s %8s %9s\n", "ms", "frames", "median", "p90", "p99", "max",
              ">100ms", "vs base");
  const auto row = [&](const char* name, const std::vector<double>& v, bool ratio) {
    std::printf("%-40s %7zu %9.1f %9.1f %9.1f %9.1f %7.1f%%", name, v.size(), Percentile(v, 0.5),
                Percentile(v, 0.9), Percentile(v, 0.99), Percentile(v, 1.0), Over(v, 100.0));
    if (ratio) {
      std::printf(" %8.2fx", Percentile(v, 0.5) / base_median);
    }
    std::printf("\n");
  };
  row("frame, odometry off (baseline)", base.frame, true);
  row("frame, odometry on", vo.frame, true);
  row("  of which features", vo.features, false);
  row("  of which localization", vo.locate, false);
  row("frame placed by the odometry", vo.tracked_frame, true);
  row("  odometry alone", vo.track, false);
  row("map upkeep, after the frames with some", vo.upkeep, false);
  row("  without the floor's scale", no_floor.upkeep, false);
  std::printf("map upkeep with the floor's scale / without: %.2fx (medians)\n",
              Percentile(vo.upkeep, 0.5) / Percentile(no_floor.upkeep, 0.5));
  std::printf("frames that tried the cameras: %d of %zu with the odometry, %d of %zu without\n",
              vo.located, vo.frame.size(), base.located, base.frame.size());
  std::printf(
      "a frame = its features + localization against the cameras + the odometry (what the "
      "session does before sending its update); the map upkeep (new points, local bundle "
      "adjustment, semantic map) runs after the update is sent; vs base = median / the "
      "baseline's median in this run\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: camnav_bench_track DIR [REPEATS]  (DIR: a camnav sim output with walks)\n";
    return 2;
  }
  return Run(argv[1], argc > 2 ? std::max(1, std::atoi(argv[2])) : 1);
}
