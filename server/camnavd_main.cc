// camnavd: the camnav daemon. Serves the web client, the REST API and (later) WebSocket
// sessions for one building on one port. See docs/interfaces.md and ARCHITECTURE.md.
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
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
#include <boost/beast/ssl.hpp>
#include <nlohmann/json.hpp>

#include "config/building_loader.h"
#include "config/vocabulary_file.h"
#include "core/route/route.h"
#include "media/camera_source.h"
#include "server/admin.h"
#include "server/camera_ingest.h"
#include "server/daemon_options.h"
#include "server/demo_walks.h"
#include "server/http_router.h"
#include "server/http_server.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/semantic_store.h"
#include "server/session_registry.h"
#include "server/sha256.h"
#include "server/storage.h"
#include "server/ws_session.h"

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using camnav::server::Log;
using camnav::server::LogLevel;

constexpr int kExitBadInput = 2;

// GET /readyz over `stream` (connected); 0 when it answers 200.
template <class Stream>
int ReadyzOver(Stream& stream, const std::string& host) {
  http::request<http::empty_body> req{http::verb::get, "/readyz", 11};
  req.set(http::field::host, host);
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  std::cout << res.body();
  return res.result() == http::status::ok ? 0 : 1;
}

// GET /readyz on a running daemon (over TLS when it serves TLS: a local probe, so its
// certificate is not checked); 0 when it answers 200 within the timeout.
int Healthcheck(const std::string& listen, bool tls) {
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
    if (!tls) return ReadyzOver(stream, host);
    asio::ssl::context ctx(asio::ssl::context::tls_client);
    ctx.set_verify_mode(asio::ssl::verify_none);
    camnav::server::TlsStream secure(std::move(stream), ctx);
    secure.handshake(asio::ssl::stream_base::client);
    return ReadyzOver(secure, host);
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
  std::string config_path;
  CLI::App app{"camnavd: the camnav daemon"};
  app.add_option("--config", config_path,
                 "daemon.json with these settings; options given here as well override it");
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
  app.add_option("--data", options.data_dir,
                 "folder of the database (building versions); created when missing");
  app.add_option("--trajectory-hours", options.trajectory_hours,
                 "hours session trajectories are kept (with --data)")
      ->capture_default_str();
  app.add_option("--admin-token-file", options.admin_token_file,
                 "file whose first line is the admin bearer token (16+ characters)");
  app.add_option("--demo-walks", options.demo_walks_dir,
                 "a camnav sim output folder whose walks the web client offers to play");
  app.add_option("--tls-cert", options.tls_cert,
                 "PEM certificate (chain) for HTTPS and WSS on the port (with --tls-key)");
  app.add_option("--tls-key", options.tls_key, "PEM private key of --tls-cert");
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
  if (!config_path.empty()) {
    // The file's settings, then the ones given on the command line on top.
    camnav::server::DaemonOptions from_file = options;
    if (const auto bad = camnav::server::LoadDaemonConfig(config_path, from_file)) {
      std::cerr << "camnavd: --config: " << *bad << "\n";
      return kExitBadInput;
    }
    const auto given = [&](const char* name) { return app.count(name) > 0; };
    if (given("--building")) from_file.building_path = options.building_path;
    if (given("--listen")) from_file.listen = options.listen;
    if (given("--web-root")) from_file.web_root = options.web_root;
    if (given("--io-threads")) from_file.io_threads = options.io_threads;
    if (given("--vision-threads")) from_file.vision_threads = options.vision_threads;
    if (given("--vocabulary")) from_file.vocabulary_path = options.vocabulary_path;
    if (given("--data")) from_file.data_dir = options.data_dir;
    if (given("--admin-token-file")) from_file.admin_token_file = options.admin_token_file;
    if (given("--trajectory-hours")) from_file.trajectory_hours = options.trajectory_hours;
    if (given("--demo-walks")) from_file.demo_walks_dir = options.demo_walks_dir;
    if (given("--tls-cert")) from_file.tls_cert = options.tls_cert;
    if (given("--tls-key")) from_file.tls_key = options.tls_key;
    options = from_file;
  }
  if (healthcheck) return Healthcheck(options.listen, !options.tls_cert.empty());
  if (const auto bad = options.Check()) {
    std::cerr << "camnavd: " << *bad << "\n";
    return kExitBadInput;
  }

  // Storage: building versions, in DIR/camnav.db.
  std::shared_ptr<camnav::server::Storage> storage;
  if (!options.data_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.data_dir, ec);
    std::string error;
    storage = camnav::server::Storage::Open(
        (std::filesystem::path(options.data_dir) / "camnav.db").string(), error);
    if (!storage) {
      std::cerr << "camnavd: --data: " << error << "\n";
      return kExitBadInput;
    }
  }
  // The building: the file given (stored as the active version when it differs from it), or
  // the stored active version.
  camnav::config::LoadOptions load_options;
  load_options.base_dir = options.building_path.empty()
                              ? options.data_dir
                              : std::filesystem::path(options.building_path).parent_path().string();
  if (load_options.base_dir.empty()) load_options.base_dir = ".";
  std::string text;
  std::string what = options.building_path;
  int64_t version = 0;
  if (!options.building_path.empty()) {
    std::ifstream in(options.building_path, std::ios::binary);
    std::ostringstream content;
    content << in.rdbuf();
    if (!in) {
      std::cerr << "camnavd: cannot read " << options.building_path << "\n";
      return kExitBadInput;
    }
    text = content.str();
  } else if (storage) {
    std::string error;
    const auto active = storage->ActiveBuilding(error);
    if (!active) {
      std::cerr << "camnavd: " << options.data_dir << " holds no building"
                << (error.empty() ? "" : ": " + error) << "; give --building\n";
      return kExitBadInput;
    }
    text = active->second;
    version = active->first.version;
    what = options.data_dir + " (version " + std::to_string(version) + ")";
  } else {
    std::cerr << "camnavd: --building FILE (or --data DIR holding a stored building) is needed\n";
    return kExitBadInput;
  }
  const auto loaded = camnav::config::LoadBuildingText(text, load_options);
  for (const auto& w : loaded.warnings) {
    Log(LogLevel::kWarn, "building file warning",
        {{"file", what}, {"path", w.path}, {"problem", w.message}});
  }
  if (!loaded.ok()) {
    for (const auto& e : loaded.errors) {
      Log(LogLevel::kError, "building file error",
          {{"file", what}, {"path", e.path}, {"problem", e.message}});
      std::cerr << "camnavd: " << what << ": " << e.ToString() << "\n";
    }
    return kExitBadInput;
  }
  if (storage && !options.building_path.empty()) {
    std::string error;
    const auto stored = storage->AddBuildingVersion(loaded.building->id(), text, error);
    if (!stored) {
      std::cerr << "camnavd: --data: cannot store the building: " << error << "\n";
      return kExitBadInput;
    }
    version = *stored;
  }
  camnav::server::AdminOptions admin_options;
  admin_options.base_dir = load_options.base_dir;
  if (!options.admin_token_file.empty()) {
    std::string error;
    const std::string token = camnav::server::ReadTokenFile(options.admin_token_file, error);
    if (token.empty()) {
      std::cerr << "camnavd: --admin-token-file: " << error << "\n";
      return kExitBadInput;
    }
    admin_options.token_sha256 = camnav::server::Sha256(token);  // the token itself is not kept
  }

  camnav::server::WsOptions ws_options;
  std::string vocabulary_error;
  ws_options.session.locate.vocabulary =
      camnav::config::LoadVocabularyOption(options.vocabulary_path, vocabulary_error);
  if (!vocabulary_error.empty()) {
    std::cerr << "camnavd: --vocabulary: " << vocabulary_error << "\n";
    return kExitBadInput;
  }
  const camnav::server::IngestOptions ingest_options;
  for (const auto& bad : {ws_options.Check(), ingest_options.Check()}) {
    if (bad) {
      std::cerr << "camnavd: " << *bad << "\n";
      return kExitBadInput;
    }
  }
  camnav::media::SetStreamDefaults();

  // The served state, replaced whole when an admin switches the building; replaced states'
  // cameras are stopped, and the states kept until exit (sessions may still hold them).
  std::mutex state_mutex;
  std::shared_ptr<const camnav::server::AppState> current;
  std::vector<std::shared_ptr<const camnav::server::AppState>> retired;
  auto base = std::make_shared<camnav::server::AppState>();
  base->web_root = options.web_root;
  if (!options.demo_walks_dir.empty()) {
    auto demo = camnav::server::LoadDemoWalks(options.demo_walks_dir);
    if (const auto* bad = std::get_if<std::string>(&demo)) {
      std::cerr << "camnavd: --demo-walks: " << *bad << "\n";
      return kExitBadInput;
    }
    base->demo = std::make_shared<const camnav::server::DemoWalks>(
        std::move(std::get<camnav::server::DemoWalks>(demo)));
  }
  base->metrics = std::make_shared<camnav::server::Metrics>();
  base->sessions = std::make_shared<camnav::server::SessionRegistry>();
  base->locate = std::make_shared<const camnav::LocateOptions>(ws_options.session.locate);
  if (storage) base->writer = std::make_shared<camnav::server::StorageWriter>(storage);
  const auto make_state = [&](std::shared_ptr<const camnav::Building> building, int64_t v) {
    auto next = std::make_shared<camnav::server::AppState>(*base);
    next->building = building;
    next->graph = std::make_shared<const camnav::RouteGraph>(*building);
    next->building_version = v;
    // The version's semantic map, as stored so far.
    next->semantic = std::make_shared<camnav::server::SemanticStore>(building);
    if (storage && v > 0) {
      std::string error;
      next->semantic->Load(storage->SemanticPoints(v, 200000, error));
      if (!error.empty()) {
        Log(LogLevel::kWarn, "cannot read the semantic map", {{"version", v}, {"error", error}});
      }
    }
    next->cameras = std::make_shared<camnav::server::CameraSet>(
        building, ingest_options, ws_options.session.locate,
        std::vector<camnav::LocateMethod>{ws_options.session.method});
    next->cameras->Start();
    return std::shared_ptr<const camnav::server::AppState>(std::move(next));
  };
  base->admin = std::make_shared<camnav::server::Admin>(
      storage, admin_options, [&](std::shared_ptr<const camnav::Building> building, int64_t v) {
        auto next = make_state(std::move(building), v);
        const std::lock_guard lock(state_mutex);
        current->cameras->RequestStop();
        retired.push_back(std::move(current));
        current = std::move(next);
      });
  current = make_state(loaded.building, version);
  const auto provider = [&] {
    const std::lock_guard lock(state_mutex);
    return current;
  };

  asio::io_context io(options.io_threads);
  asio::thread_pool vision(static_cast<size_t>(options.vision_threads));
  camnav::server::HttpServer server(io, options, provider, vision, ws_options);
  if (const auto error = server.Start()) {
    Log(LogLevel::kError, "cannot start", {{"error", *error}});
    std::cerr << "camnavd: " << *error << "\n";
    return kExitBadInput;
  }
  const auto at = camnav::server::ParseListen(options.listen);
  const std::string shown_host = at->host == "0.0.0.0" ? "127.0.0.1" : at->host;
  const std::string url = (options.tls_cert.empty() ? "http://" : "https://") + shown_host + ":" +
                          std::to_string(server.port()) + "/";
  Log(LogLevel::kInfo, "listening",
      {{"url", url},
       {"building", loaded.building->id()},
       {"version", version},
       {"port", server.port()}});
  std::cerr << "camnavd: serving " << loaded.building->name() << " at " << url << "\n";

  // Trajectories expire: at start, then every hour.
  asio::steady_timer expiry(io);
  std::function<void()> expire = [&] {
    if (base->writer) {
      const auto retention = std::chrono::hours(options.trajectory_hours);
      base->writer->Post([retention](camnav::server::Storage& s) {
        const auto before = std::chrono::duration_cast<std::chrono::seconds>(
                                (std::chrono::system_clock::now() - retention).time_since_epoch())
                                .count();
        std::string error;
        const int64_t n = s.ExpireSessions(before, error);
        if (n > 0) Log(LogLevel::kInfo, "sessions expired", {{"sessions", n}});
      });
    }
    expiry.expires_after(std::chrono::hours(1));
    expiry.async_wait([&](beast::error_code ec) {
      if (!ec) expire();
    });
  };
  expire();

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
    provider()->cameras->RequestStop();
    expiry.cancel();
    server.Stop();
    wait_for_drain();
  });

  std::vector<std::thread> threads;
  for (int i = 1; i < options.io_threads; ++i) threads.emplace_back([&io] { io.run(); });
  io.run();
  for (auto& t : threads) t.join();
  {
    const std::lock_guard lock(state_mutex);
    for (const auto& r : retired) r->cameras->RequestStop();
    current->cameras->Stop(std::chrono::milliseconds(500));
    for (const auto& r : retired) r->cameras->Stop(std::chrono::milliseconds(100));
  }
  vision.join();
  return 0;
}
