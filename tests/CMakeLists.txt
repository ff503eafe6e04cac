find_package(GTest REQUIRED)
include(GoogleTest)

camnav_executable(camnav_unit_tests
  SOURCES
    unit/geometry_test.cc
    unit/building_test.cc
    unit/sim_render_test.cc
    unit/two_view_test.cc
    unit/image_pair_test.cc unit/patch_refine_test.cc
    unit/locate_test.cc
    unit/vocabulary_test.cc
    unit/route_test.cc
    unit/nav_session_test.cc
    unit/vo_tracker_test.cc
    unit/floor_step_test.cc unit/fix_bias_test.cc
    unit/heading_reference_test.cc unit/dead_reckoning_test.cc
    unit/semantic_map_test.cc
    unit/calibration_test.cc
    config/building_loader_test.cc
    config/bad_buildings_test.cc
    config/vocabulary_file_test.cc
    server/http_router_test.cc
    server/storage_test.cc
    server/demo_walks_test.cc
    server/multipart_test.cc
  LIBS camnav_config camnav_server camnav_core_sim camnav_core_locate camnav_core_place camnav_core_route camnav_core_vo camnav_core_nav camnav_core_semantic
    GTest::gtest_main
    GTest::gmock)
target_compile_definitions(camnav_unit_tests PRIVATE
  CAMNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(camnav_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# ---- structure and style -------------------------------------------------------------------------
get_property(core_layers GLOBAL PROPERTY CAMNAV_CORE_LAYERS)
string(REPLACE ";" "\n" layers_text "${core_layers}")
file(WRITE ${CMAKE_BINARY_DIR}/core_layers.txt "${layers_text}\n")
add_test(NAME core_layering
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DLAYERS_FILE=${CMAKE_BINARY_DIR}/core_layers.txt
                 -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake)
set_tests_properties(core_layering PROPERTIES LABELS structure)

add_test(NAME layering_check_catches_violations
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/integration/layering_check_test.sh
                 ${CMAKE_COMMAND} ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake)
set_tests_properties(layering_check_catches_violations PROPERTIES LABELS structure)

find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME clang_format
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/format --check)
  set_tests_properties(clang_format PROPERTIES LABELS structure
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()

# ---- the commands, end to end --------------------------------------------------------------------
add_test(NAME cli_check
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/integration/cli_check_test.sh
                 $<TARGET_FILE:camnav> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_check PROPERTIES LABELS integration)

find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME camnavd_smoke
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/integration/camnavd_smoke_test.py
                 $<TARGET_FILE:camnavd> ${PROJECT_SOURCE_DIR})
set_tests_properties(camnavd_smoke PROPERTIES LABELS integration TIMEOUT 60)

# ---- fuzzing (a clang tree of its own, see scripts/fuzz) -----------------------------------------
find_program(CLANGXX clang++)
if(CLANGXX)
  add_test(NAME fuzz_building_loader_60s
           COMMAND ${CMAKE_COMMAND} -E env CAMNAV_FUZZ_BUILD_DIR=${CMAKE_BINARY_DIR}/fuzz
                   bash ${PROJECT_SOURCE_DIR}/scripts/fuzz 60 fuzz_building_loader)
  set_tests_properties(fuzz_building_loader_60s PROPERTIES LABELS fuzz TIMEOUT 900)
endif()

add_test(NAME camnav_sim
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/integration/sim_test.py
                 $<TARGET_FILE:camnav> ${PROJECT_SOURCE_DIR})
set_tests_properties(camnav_sim PROPERTIES LABELS integration TIMEOUT 600)

# Real photos with LIDAR ground truth, beside the project (../shared/data); skipped without them.
set(CAMNAV_SHARED_DATA ${PROJECT_SOURCE_DIR}/../shared/data CACHE PATH "Test data with ground truth")
add_test(NAME strecha_relpose
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/integration/strecha_relpose_test.py
                 $<TARGET_FILE:camnav> ${CAMNAV_SHARED_DATA}/strecha-herzjesu-p8 --max-angle-deg 22)
set_tests_properties(strecha_relpose PROPERTIES LABELS integration SKIP_RETURN_CODE 77
                     TIMEOUT 600)
add_test(NAME strecha_relpose_all_pairs
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/integration/strecha_relpose_test.py
                 $<TARGET_FILE:camnav> ${CAMNAV_SHARED_DATA}/strecha-herzjesu-p8)
set_tests_properties(strecha_relpose_all_pairs PROPERTIES LABELS accuracy SKIP_RETURN_CODE 77
                     TIMEOUT 1200)

camnav_executable(camnav_data_tests SOURCES data/strecha_intrinsics_test.cc
  LIBS camnav_core_features nlohmann_json::nlohmann_json opencv_imgcodecs GTest::gtest_main)
target_compile_definitions(camnav_data_tests PRIVATE CAMNAV_SHARED_DATA="${CAMNAV_SHARED_DATA}")
gtest_discover_tests(camnav_data_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS integration TIMEOUT 600)
add_test(NAME strecha_rescaled_all_pairs
         COMMAND camnav_data_tests --gtest_filter=StrechaDifferentIntrinsics.RelativePoseOfRescaledCroppedPairs)
set_tests_properties(strecha_rescaled_all_pairs PROPERTIES LABELS accuracy TIMEOUT 1200
                     ENVIRONMENT CAMNAV_STRECHA_MAX_ANGLE_DEG=180)

add_test(NAME camnav_eval_smoke
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/integration/eval_smoke_test.py
                 $<TARGET_FILE:camnav> ${PROJECT_SOURCE_DIR})
set_tests_properties(camnav_eval_smoke PROPERTIES LABELS integration TIMEOUT 900)

# Renders tests/sim/NAME.scenario.json once into build/test-renders/NAME, as the test fixture
# NAME (dashes as underscores) for the tests that play it.
function(camnav_test_render name)
  string(REPLACE "-" "_" fixture ${name})
  add_test(NAME render_${fixture}
           COMMAND $<TARGET_FILE:camnav> sim --scenario ${PROJECT_SOURCE_DIR}/tests/sim/${name}.scenario.json
                   --out ${CMAKE_BINARY_DIR}/test-renders/${name})
  set_tests_properties(render_${fixture} PROPERTIES LABELS integration TIMEOUT 600
                       FIXTURES_SETUP ${fixture})
endfunction()

# A short walk in the demo building, rendered once for the tests that replay it.
set(SMOKE_WALK ${CMAKE_BINARY_DIR}/test-renders/smoke-walk)
camnav_test_render(smoke-walk)

# An end-to-end test script on the rendered smoke walk (given as its last argument).
function(camnav_walk_test name script)
  add_test(NAME ${name}
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/integration/${script}
                   ${ARGN} ${PROJECT_SOURCE_DIR} ${SMOKE_WALK})
  set_tests_properties(${name} PROPERTIES LABELS integration TIMEOUT 900
                       FIXTURES_REQUIRED smoke_walk)
endfunction()
camnav_walk_test(camnav_replay replay_test.py $<TARGET_FILE:camnav>)
camnav_walk_test(camnavd_websocket ws_session_test.py $<TARGET_FILE:camnav> $<TARGET_FILE:camnavd>)
camnav_walk_test(camnavd_admin admin_test.py $<TARGET_FILE:camnavd>)
camnav_walk_test(camnavd_rtsp_ingest rtsp_ingest_test.py $<TARGET_FILE:camnavd>)
camnav_walk_test(camnavd_tls tls_test.py $<TARGET_FILE:camnavd>)

# ---- the web pages in headless Chromium (tests/web, Node.js + playwright-core + axe-core) --------
find_program(NODE_EXECUTABLE node REQUIRED)
set(BROWSER_WALK ${CMAKE_BINARY_DIR}/test-renders/browser-walk)
camnav_test_render(browser-walk)
add_test(NAME web_phone_page
         COMMAND ${NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/web/phone_test.mjs
                 $<TARGET_FILE:camnavd> ${BROWSER_WALK})
set_tests_properties(web_phone_page PROPERTIES LABELS "integration;browser" TIMEOUT 600
                     FIXTURES_REQUIRED browser_walk)
add_test(NAME web_admin_page
         COMMAND ${NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/web/admin_test.mjs
                 $<TARGET_FILE:camnavd> ${BROWSER_WALK})
set_tests_properties(web_admin_page PROPERTIES LABELS "integration;browser" TIMEOUT 600
                     FIXTURES_REQUIRED browser_walk)

# ---- the container files against the project (Docker cannot run here) -----------------------------
add_test(NAME docker_files
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/docker_test.py ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:camnavd> $<TARGET_FILE:camnav>)
set_tests_properties(docker_files PROPERTIES LABELS structure TIMEOUT 300)
add_test(NAME web_calibration
         COMMAND ${NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/web/calibration_test.mjs
                 $<TARGET_FILE:camnavd> ${BROWSER_WALK})
set_tests_properties(web_calibration PROPERTIES LABELS "integration;browser" TIMEOUT 600
                     FIXTURES_REQUIRED browser_walk)
