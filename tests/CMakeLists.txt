find_package(GTest REQUIRED)
include(GoogleTest)

camnav_executable(camnav_unit_tests
  SOURCES
    unit/geometry_test.cc
    unit/building_test.cc
    config/building_loader_test.cc
    config/bad_buildings_test.cc
    server/http_router_test.cc
  LIBS camnav_config camnav_server GTest::gtest_main GTest::gmock)
target_compile_definitions(camnav_unit_tests PRIVATE
  CAMNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(camnav_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
