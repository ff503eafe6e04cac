# core/: the vision and navigation library. No sockets, no SQLite, no JSON (ARCHITECTURE.md).
# Each folder is one layer and one target; a layer lists the layers it may use.
camnav_core_layer(geometry
  SOURCES geometry/camera.cc geometry/rigid3.cc geometry/polygon.cc geometry/two_view.cc
    geometry/calibration.cc
  LIBS Eigen3::Eigen opencv_core opencv_imgproc opencv_calib3d)

camnav_core_layer(building
  SOURCES building/building.cc building/graph.cc
  DEPS geometry)

# Scene synthesis for measuring camnav (camnav sim): textured planar scenes, exact ray casting.
camnav_core_layer(sim
  SOURCES sim/scene.cc sim/render.cc sim/nuisance.cc sim/building_scene.cc sim/motion.cc
  DEPS building
  LIBS opencv_core opencv_imgproc)

camnav_core_layer(features
  SOURCES features/features.cc features/image_pair.cc features/patch_refine.cc
  DEPS geometry
  LIBS opencv_core opencv_imgproc opencv_features2d opencv_video)

# Appearance-based place recognition: the vocabulary tree and bag-of-words scores.
camnav_core_layer(place
  SOURCES place/vocabulary.cc
  LIBS opencv_core)

# The camera-anchored fix: camera selection, POI detection, the iSAT chain and the anchor method.
camnav_core_layer(locate
  SOURCES locate/fix.cc locate/appearance.cc locate/anchor.cc locate/camera_frame.cc locate/isat.cc
    locate/locate.cc locate/pose_refine.cc
  DEPS features building place
  LIBS opencv_calib3d Ceres::ceres)

# Routes over the landmark graph, destinations by name, turn-by-turn instructions.
camnav_core_layer(route
  SOURCES route/route.cc route/guide.cc
  DEPS building)

# Visual odometry between fixes: the local map, tracking by PnP, keyframes, local bundle
# adjustment (the navigation session now; the trace mode next).
camnav_core_layer(vo
  SOURCES vo/tracker.cc vo/bundle.cc vo/floor_step.cc vo/fix_bias.cc vo/heading_reference.cc
          vo/dead_reckoning.cc
  DEPS locate
  LIBS opencv_calib3d Ceres::ceres)

# The semantic map: map points on the floorplan, labelled by area.
camnav_core_layer(semantic
  SOURCES semantic/semantic_map.cc
  DEPS building)

# One navigation session: frames in, updates out (the daemon's sessions and camnav replay).
camnav_core_layer(nav
  SOURCES nav/session.cc
  DEPS vo route semantic
  LIBS opencv_imgproc)
