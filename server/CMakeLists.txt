find_package(OpenSSL REQUIRED)

# server/: camnavd, the daemon (HTTP, WebSocket sessions, camera ingest, metrics; later storage).
# The OpenAPI document, compiled in (configure runs again when it changes).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/api/openapi.json CAMNAV_OPENAPI_JSON)
configure_file(openapi_doc.cc.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_doc.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS api/openapi.json)

camnav_library(camnav_server
  SOURCES daemon_options.cc http_router.cc http_server.cc log.cc camera_ingest.cc metrics.cc ws_session.cc
    session_registry.cc sha256.cc storage.cc admin.cc demo_walks.cc semantic_store.cc multipart.cc ${CMAKE_CURRENT_BINARY_DIR}/openapi_doc.cc
  LIBS camnav_config camnav_media camnav_core_nav Boost::headers Threads::Threads SQLite::SQLite3
    OpenSSL::SSL)
target_compile_definitions(camnav_server PUBLIC BOOST_ASIO_NO_DEPRECATED)

camnav_executable(camnavd SOURCES camnavd_main.cc LIBS camnav_server CLI11::CLI11)
target_compile_definitions(camnavd PRIVATE
  CAMNAV_DEFAULT_WEB_ROOT="${PROJECT_SOURCE_DIR}/web")
