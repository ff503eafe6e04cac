# Benchmarks (Google Benchmark): each reports a case against a baseline measured in the same run.
find_package(benchmark REQUIRED)
camnav_executable(camnav_bench_render SOURCES render_bench.cc
  LIBS camnav_config camnav_core_sim benchmark::benchmark)
target_compile_definitions(camnav_bench_render PRIVATE CAMNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
camnav_executable(camnav_bench_locate SOURCES locate_bench.cc
  LIBS camnav_config camnav_core_locate opencv_imgcodecs nlohmann_json::nlohmann_json)
camnav_executable(camnav_bench_track SOURCES track_bench.cc
  LIBS camnav_config camnav_core_nav opencv_imgcodecs nlohmann_json::nlohmann_json)
