# libFuzzer targets; configure a separate tree with clang (scripts/fuzz does this).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "CAMNAV_FUZZ needs clang: CXX=clang++ cmake -DCAMNAV_FUZZ=ON ...")
endif()
add_executable(fuzz_building_loader fuzz_building_loader.cc)
target_link_libraries(fuzz_building_loader PRIVATE camnav_flags camnav_config)
target_link_options(fuzz_building_loader PRIVATE -fsanitize=fuzzer)
