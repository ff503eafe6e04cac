// Rendering speed: one 640x480 frame of the demo building's lobby (walls, floor, ceiling, POIs,
// posters: ~30 surfaces, 2 x 2 samples per pixel, one thread), against a baseline frame of one
// textured plane rendered in the same run. Run: build/bin/camnav_bench_render
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "config/building_loader.h"
#include "core/sim/building_scene.h"
#include "core/sim/motion.h"
#include "core/sim/render.h"

namespace {

using namespace camnav;

std::shared_ptr<const sim::Texture> Noise(int size, uint64_t seed) {
  cv::Mat m(size, size, CV_8UC3);
  cv::RNG(seed).fill(m, cv::RNG::UNIFORM, 0, 255);
  return std::make_shared<sim::Texture>(m);
}

const Intrinsics kPhone = Intrinsics::FromFieldOfView(640, 480, 63);

void BM_RenderDemoLobby(benchmark::State& state) {
  config::LoadOptions options;
  options.check_files = false;
  const auto loaded = config::LoadBuildingFile(
      std::string(CAMNAV_SOURCE_DIR) + "/floorplans/demo/building.json", options);
  sim::SceneStyle style;
  style.wall = Noise(512, 1);
  style.floor = Noise(512, 2);
  style.ceiling = Noise(256, 3);
  style.default_poi = Noise(256, 4);
  for (int i = 0; i < 6; ++i) {
    style.posters.push_back({Eigen::Vector3d(0.05, 2.0 + 1.5 * i, 1.5), Eigen::Vector3d::UnitX(),
                             0.8, 1.0, Noise(256, 10 + static_cast<uint64_t>(i)), "p"});
  }
  const auto built = sim::BuildScene(*loaded.building, 0, style);
  const auto pose = sim::MakePhonePose(Eigen::Vector3d(6.3, 9.1, 1.5), 105, -5, 0);
  state.counters["surfaces"] = static_cast<double>(built.scene.surfaces.size());
  for (auto _ : state) {
    benchmark::DoNotOptimize(sim::Render(built.scene, kPhone, pose.cam_from_floor));
  }
}
BENCHMARK(BM_RenderDemoLobby)->Unit(benchmark::kMillisecond);

void BM_RenderOnePlaneBaseline(benchmark::State& state) {
  sim::Surface wall = sim::FacingRectangle({5, 0, 1.5}, {-1, 0, 0}, {0, 0, 1}, 20, 10);
  wall.texture = Noise(512, 1);
  const sim::Scene scene{{wall}, {}, {}};
  const auto pose = sim::MakePhonePose(Eigen::Vector3d(0, 0, 1.5), 0, 0, 0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(sim::Render(scene, kPhone, pose.cam_from_floor));
  }
}
BENCHMARK(BM_RenderOnePlaneBaseline)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
