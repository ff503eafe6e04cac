cmake_minimum_required(VERSION 3.25)
project(camnav VERSION 0.1.0 LANGUAGES CXX)

# ---- options ---------------------------------------------------------------------------------
option(CAMNAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CAMNAV_BUILD_TESTS "Build the test suite" ON)
option(CAMNAV_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(CAMNAV_WERROR "Treat warnings as errors" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(CamnavTargets)

# ---- dependencies (Debian 12 packages, see scripts/install-deps) ------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d video videoio)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Boost 1.81 EXACT REQUIRED)
find_package(Threads REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(SQLite3 REQUIRED)

# ---- the layers -------------------------------------------------------------------------------
add_subdirectory(core)
add_subdirectory(config)
add_subdirectory(media)
add_subdirectory(server)
add_subdirectory(tools)
add_subdirectory(bench)

if(CAMNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CAMNAV_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
