# media/: camera sources and images through OpenCV's video and image I/O, for camnav and camnavd.
camnav_library(camnav_media
  SOURCES camera_source.cc
  LIBS opencv_core opencv_imgcodecs opencv_videoio)
