// camnavd: the camnav daemon. Serves the web client, the REST API and (later) WebSocket
// sessions for one building on one port. See docs/interfaces.md and ARCHITECTURE.md.
#include <csignal>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

#include "config/building_loader.h"
#include "config/vocabulary_file.h"
#include "core/route/route.h"
#include "media/camera_source.h"
#include "server/camera_ingest.h"
#include "server/daemon_options.h"
#include "server/http_router.h"
#include "server/http_server.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/session_registry.h"
#include "server/ws_session.h"

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using camnav::server::Log;
using camnav::server::LogLevel;

constexpr int kExitBadInput = 2;

// GET /readyz on a running daemon; 0 when it answers 200 within the timeout.
int Healthcheck(const std::string& listen) {
  const auto at = camnav::server::ParseListen(listen);
  if (!at) {
    std::cerr << "camnavd: --listen must be host:port\n";
    return kExitBadInput;
  }
  const std::string host = (at->host == "0.0.0.0" || at->host == "::") ? "127.0.0.1" : at->host;
  try {
    asio::io_context io;
    beast::tcp_stream stream(io);
    stream.expires_after(std::chrono::seconds(3));
    stream.connect(asio::ip::tcp::endpoint(asio::ip::make_address(host), at->port));
    http::request<http::empty_body> req{http::verb::get, "/readyz", 11};
    req.set(http::field::host, host);
    http::write(stream, req);
    beast::flat_buffer buffer;
    http::response<http::string_body> res;
    http::read(stream, buffer, res);
    std::cout << res.body();
    return res.result() == http::status::ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "camnavd: healthcheck failed: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  camnav::server::DaemonOptions options;
#ifdef CAMNAV_DEFAULT_WEB_ROOT
  options.web_root = CAMNAV_DEFAULT_WEB_ROOT;
#endif
  bool healthcheck = false;
  CLI::App app{"camnavd: the camnav daemon"};
  app.add_option("--building", options.building_path, "camnav.building/1 file to serve");
  app.add_option("--listen", options.listen, "host:port to listen on")->capture_default_str();
  app.add_option("--web-root", options.web_root, "folder of the web client's static files")
      ->capture_default_str();
  app.add_option("--io-threads", options.io_threads, "threads for network I/O")
      ->capture_default_str();
  app.add_option("--vision-threads", options.vision_threads,
                 "threads for localization (phone frames and camera features)")
      ->capture_default_str();
  app.add_option("--vocabulary", options.vocabulary_path,
                 "vocabulary file for camera selection (default: the shipped one; none: off)");
  app.add_flag("--healthcheck", healthcheck,
               "probe a running camnavd's /readyz at --listen and exit 0 when ready");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "camnavd: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (healthcheck) return Healthcheck(options.listen);
  if (const auto bad = options.Check()) {
    std::cerr << "camnavd: " << *bad << "\n";
    return kExitBadInput;
  }

  const auto loaded = camnav::config::LoadBuildingFile(options.building_path);
  for (const auto& w : loaded.warnings) {
    Log(LogLevel::kWarn, "building file warning",
        {{"file", options.building_path}, {"path", w.path}, {"problem", w.message}});
  }
  if (!loaded.ok()) {
    for (const auto& e : loaded.errors) {
      Log(LogLevel::kError, "building file error",
          {{"file", options.building_path}, {"path", e.path}, {"problem", e.message}});
      std::cerr << "camnavd: " << options.building_path << ": " << e.ToString() << "\n";
    }
    return kExitBadInput;
  }

  camnav::server::WsOptions ws_options;
  std::string vocabulary_error;
  ws_options.session.locate.vocabulary =
      camnav::config::LoadVocabularyOption(options.vocabulary_path, vocabulary_error);
  if (!vocabulary_error.empty()) {
    std::cerr << "camnavd: --vocabulary: " << vocabulary_error << "\n";
    return kExitBadInput;
  }
  camnav::media::SetStreamDefaults();
  auto state = std::make_shared<camnav::server::AppState>();
  state->building = loaded.building;
  state->graph = std::make_shared<const camnav::RouteGraph>(*loaded.building);
  state->web_root = options.web_root;
  state->metrics = std::make_shared<camnav::server::Metrics>();
  state->sessions = std::make_shared<camnav::server::SessionRegistry>();
  state->cameras = std::make_shared<camnav::server::CameraSet>(
      loaded.building, camnav::server::IngestOptions{}, ws_options.session.locate,
      std::vector<camnav::LocateMethod>{ws_options.session.method});
  const std::shared_ptr<const camnav::server::AppState> snapshot = state;

  asio::io_context io(options.io_threads);
  asio::thread_pool vision(static_cast<size_t>(options.vision_threads));
  camnav::server::HttpServer server(
      io, options, [snapshot] { return snapshot; }, vision, ws_options);
  if (const auto error = server.Start()) {
    Log(LogLevel::kError, "cannot start", {{"error", *error}});
    std::cerr << "camnavd: " << *error << "\n";
    return kExitBadInput;
  }
  const auto at = camnav::server::ParseListen(options.listen);
  const std::string shown_host = at->host == "0.0.0.0" ? "127.0.0.1" : at->host;
  const std::string url = "http://" + shown_host + ":" + std::to_string(server.port()) + "/";
  Log(LogLevel::kInfo, "listening",
      {{"url", url}, {"building", loaded.building->id()}, {"port", server.port()}});
  std::cerr << "camnavd: serving " << loaded.building->name() << " at " << url << "\n";

  asio::signal_set signals(io, SIGINT, SIGTERM);
  asio::steady_timer drain(io);
  // After a signal: check every 20 ms whether the connections have drained, up to the grace.
  std::chrono::steady_clock::time_point stop_deadline;
  std::function<void()> wait_for_drain = [&] {
    if (server.active_connections() == 0 || std::chrono::steady_clock::now() >= stop_deadline) {
      Log(LogLevel::kInfo, "stopped", {{"open_connections", server.active_connections()}});
      io.stop();
      return;
    }
    drain.expires_after(std::chrono::milliseconds(20));
    drain.async_wait([&](beast::error_code) { wait_for_drain(); });
  };
  signals.async_wait([&](beast::error_code ec, int signal_number) {
    if (ec) return;
    Log(LogLevel::kInfo, "shutting down", {{"signal", signal_number}});
    stop_deadline = std::chrono::steady_clock::now() + options.shutdown_grace;
    state->cameras->RequestStop();
    server.Stop();
    wait_for_drain();
  });

  state->cameras->Start();
  std::vector<std::thread> threads;
  for (int i = 1; i < options.io_threads; ++i) threads.emplace_back([&io] { io.run(); });
  io.run();
  for (auto& t : threads) t.join();
  state->cameras->Stop(std::chrono::milliseconds(500));
  vision.join();
  return 0;
}
