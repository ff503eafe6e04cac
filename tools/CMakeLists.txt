# The `camnav` command for offline jobs (docs/interfaces.md).
camnav_executable(camnav
  SOURCES camnav_main.cc walk_score.cc cmd_check.cc cmd_floorplan.cc cmd_sim.cc cmd_views.cc cmd_relpose.cc cmd_locate.cc cmd_eval.cc cmd_vocabulary.cc cmd_route.cc cmd_replay.cc locate_pipeline.cc image_checks.cc sim_textures.cc
  LIBS camnav_config camnav_media camnav_core_sim camnav_core_locate camnav_core_route camnav_core_nav CLI11::CLI11 opencv_core opencv_imgproc
       opencv_imgcodecs opencv_videoio)
