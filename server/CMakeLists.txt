# server/: camnavd, the daemon (HTTP, later WebSocket, camera ingest, storage).
camnav_library(camnav_server
  SOURCES daemon_options.cc http_router.cc http_server.cc log.cc camera_ingest.cc metrics.cc ws_session.cc
    session_registry.cc
  LIBS camnav_config camnav_media camnav_core_nav Boost::headers Threads::Threads)
target_compile_definitions(camnav_server PUBLIC BOOST_ASIO_NO_DEPRECATED)

camnav_executable(camnavd SOURCES camnavd_main.cc LIBS camnav_server CLI11::CLI11)
target_compile_definitions(camnavd PRIVATE
  CAMNAV_DEFAULT_WEB_ROOT="${PROJECT_SOURCE_DIR}/web")
