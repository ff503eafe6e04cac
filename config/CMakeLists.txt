# config/: file formats (JSON Schema, loading, validation) -> core structs.
camnav_library(camnav_config
  SOURCES json_reader.cc building_loader.cc building_json.cc scenario.cc vocabulary_file.cc nav_json.cc
  LIBS camnav_core_building camnav_core_sim camnav_core_place camnav_core_nav nlohmann_json::nlohmann_json)
target_compile_definitions(camnav_config PRIVATE
  CAMNAV_VOCABULARY_DIR="${PROJECT_SOURCE_DIR}/config/vocabulary")
