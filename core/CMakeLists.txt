# core/: the vision and navigation library. No sockets, no SQLite, no JSON (ARCHITECTURE.md).
# Each folder is one layer and one target; a layer lists the layers it may use.
camnav_core_layer(geometry
  SOURCES geometry/camera.cc geometry/rigid3.cc geometry/polygon.cc
  LIBS Eigen3::Eigen)

camnav_core_layer(building
  SOURCES building/building.cc building/graph.cc
  DEPS geometry)
