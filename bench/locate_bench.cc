// Localization speed: every single-pose phone frame of a rendered scenario (camnav sim output),
// located by `auto` with each feature type and by `isat`, one thread; per-stage medians and the
// distribution of the whole, as ratios against a plain baseline measured in the same run (SIFT,
// brute-force matching over the whole frames, the essential matrix: `isat` with SIFT).
// Run: scripts/bench-locate (renders the 720p sweep first), or
//      build/bin/camnav_bench_locate DIR [REPEATS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bench/sim_output.h"
#include "config/building_loader.h"
#include "core/locate/locate.h"

namespace {

namespace fs = std::filesystem;
using namespace camnav;

struct Frame {
  cv::Mat phone;
  std::map<size_t, cv::Mat> cameras;
  std::optional<Eigen::Vector3d> gravity;
};

using bench::Percentile;

int Run(const fs::path& dir, int repeats) {
  const auto sim = bench::LoadSimOutput(dir);
  if (!sim) return 2;
  const Building& b = *sim->building;
  const Intrinsics* k = &sim->phone;
  const nlohmann::json& manifest = sim->manifest;
  std::vector<Frame> frames;
  for (const auto& seq : manifest["sequences"]) {
    if (seq["kind"] != "pose") continue;
    std::ifstream tf(dir / seq["truth"].get<std::string>());
    std::string line;
    std::getline(tf, line);
    // Only which camera frame goes with the phone frame is read here; nothing is scored.
    const auto truth = nlohmann::json::parse(line);
    Frame f;
    f.phone = cv::imread((dir / truth["file"].get<std::string>()).string(), cv::IMREAD_GRAYSCALE);
    for (const auto& [cam_id, index] : truth["camera_frames"].items()) {
      char name[32];
      std::snprintf(name, sizeof name, "%05zu.png", index.get<size_t>());
      if (const auto cam = b.FindCamera(cam_id)) {
        f.cameras[*cam] =
            cv::imread((dir / "cameras" / cam_id / name).string(), cv::IMREAD_GRAYSCALE);
      }
    }
    std::ifstream sf(dir / seq["sensors"].get<std::string>());
    if (std::getline(sf, line)) {
      const auto g = nlohmann::json::parse(line)["gravity"];
      f.gravity = Eigen::Vector3d(g[0], g[1], g[2]);
    }
    frames.push_back(std::move(f));
  }
  cv::setNumThreads(1);
  std::printf("%zu phone frames %dx%d, %d repeats, one thread\n", frames.size(), k->width,
              k->height, repeats);
  std::printf("%-11s %9s %9s %9s %8s %9s %9s %9s %9s %9s %10s\n", "run", "median", "p90", "max",
              ">100ms", "features", "match", "pose", "align", "check", "vs base");
  double sift_median = 0.0;
  std::string slowest;
  // The baseline first: SIFT, brute-force matching over the whole frames, the essential matrix
  // (the iSAT chain); then what camnav runs.
  const std::pair<FeatureType, LocateMethod> runs[] = {{FeatureType::kSift, LocateMethod::kIsat},
                                                       {FeatureType::kBrisk, LocateMethod::kAuto},
                                                       {FeatureType::kOrb, LocateMethod::kAuto},
                                                       {FeatureType::kSift, LocateMethod::kAuto},
                                                       {FeatureType::kBrisk, LocateMethod::kIsat}};
  // CAMNAV_BENCH_TILTS=1: also the anchors of synthesised steep POI views (eval --poi-tilt).
  const bool tilts = std::getenv("CAMNAV_BENCH_TILTS") != nullptr;
  for (const auto& [type, method] : runs) {
    LocateOptions options;
    options.phone_features.type = type;
    if (tilts) options.poi_tilts_deg = {-60.0, 60.0};
    std::vector<std::vector<CameraFrameFeatures>> prepared;
    for (const Frame& f : frames) {
      std::vector<CameraFrameFeatures> cams;
      for (const auto& [c, img] : f.cameras) {
        cams.push_back(PrepareCameraFrame(b, c, img, options, {method}));
      }
      prepared.push_back(std::move(cams));
    }
    std::vector<double> total, features, match, pose, align, check;
    for (int r = 0; r < repeats; ++r) {
      for (size_t i = 0; i < frames.size(); ++i) {
        Lap lap;
        const Features phone = ExtractFeatures(frames[i].phone, options.phone_features);
        const double feature_ms = lap();
        const Fix fix =
            Locate(b, frames[i].phone, phone, *k, prepared[i], frames[i].gravity, method, options);
        total.push_back(feature_ms + lap());
        features.push_back(feature_ms);
        match.push_back(fix.stages.match_ms);
        pose.push_back(fix.stages.pose_ms);
        align.push_back(fix.stages.align_ms);
        check.push_back(fix.stages.check_ms);
      }
    }
    const double median = Percentile(total, 0.5);
    const std::string name = std::string(FeatureTypeName(type)) + " " + LocateMethodName(method);
    slowest += name + " p90 by stage: features " + std::to_string(Percentile(features, 0.9)) +
               ", match " + std::to_string(Percentile(match, 0.9)) + ", pose " +
               std::to_string(Percentile(pose, 0.9)) + ", align " +
               std::to_string(Percentile(align, 0.9)) + "\n";
    if (sift_median == 0.0) sift_median = median;
    const double over = static_cast<double>(
        std::count_if(total.begin(), total.end(), [](double t) { return t > 100; }));
    std::printf("%-11s %9.1f %9.1f %9.1f %7.0f%% %9.1f %9.1f %9.1f %9.1f %9.1f %9.2fx\n",
                name.c_str(), median, Percentile(total, 0.9), Percentile(total, 1.0),
                100.0 * over / static_cast<double>(total.size()), Percentile(features, 0.5),
                Percentile(match, 0.5), Percentile(pose, 0.5), Percentile(align, 0.5),
                Percentile(check, 0.5), median / sift_median);
  }
  std::printf("%s\n", slowest.c_str());
  std::printf(
      "milliseconds per phone frame (stage columns are medians; isat's pose includes its "
      "checks); vs base = median / the baseline's median in this run (sift isat: SIFT, brute "
      "force over whole frames, essential matrix)\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::cerr << "usage: camnav_bench_locate RENDERED_SCENARIO_DIR [REPEATS]\n";
    return 2;
  }
  const int repeats = argc == 3 ? std::max(1, std::atoi(argv[2])) : 3;
  return Run(argv[1], repeats);
}
