# config/: file formats (JSON Schema, loading, validation) -> core structs.
camnav_library(camnav_config
  SOURCES json_reader.cc building_loader.cc building_json.cc scenario.cc
  LIBS camnav_core_building camnav_core_sim nlohmann_json::nlohmann_json)
