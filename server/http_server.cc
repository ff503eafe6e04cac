#include "server/http_server.h"

#include <atomic>
#include <map>
#include <mutex>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket/rfc6455.hpp>
#include <nlohmann/json.hpp>

#include "server/http_router.h"
#include "server/log.h"
#include "server/ws_session.h"

namespace camnav::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

constexpr uint32_t kMaxHeaderBytes = 16 * 1024;

// The server's TLS settings from a PEM certificate chain and private key; the problem, naming
// the file, when they cannot be used.
std::optional<std::string> LoadTls(asio::ssl::context& ctx, const std::string& cert,
                                   const std::string& key) {
  beast::error_code ec;
  ctx.set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                      asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
                      asio::ssl::context::no_tlsv1_1 | asio::ssl::context::single_dh_use,
                  ec);
  if (ec) return "TLS: " + ec.message();
  if (ctx.use_certificate_chain_file(cert, ec); ec) {
    return "--tls-cert " + cert + ": not a readable PEM certificate (" + ec.message() + ")";
  }
  if (ctx.use_private_key_file(key, asio::ssl::context::pem, ec); ec) {
    return "--tls-key " + key + ": not a readable PEM private key (" + ec.message() + ")";
  }
  if (SSL_CTX_check_private_key(ctx.native_handle()) != 1) {
    return "--tls-key " + key + " does not belong to the certificate in " + cert;
  }
  return std::nullopt;
}

}  // namespace

struct HttpServer::Impl : std::enable_shared_from_this<HttpServer::Impl> {
  Impl(asio::io_context& io_context, DaemonOptions opts, StateProvider provider,
       asio::thread_pool& vision_pool, const WsOptions& ws)
      : io(io_context),
        options(std::move(opts)),
        state(std::move(provider)),
        vision(vision_pool),
        ws_options(ws),
        acceptor(asio::make_strand(io_context)) {}

  void Accept();

  asio::io_context& io;
  DaemonOptions options;
  StateProvider state;
  asio::thread_pool& vision;
  WsOptions ws_options;
  tcp::acceptor acceptor;
  std::optional<asio::ssl::context> tls;  // set: every connection speaks TLS
  std::atomic<bool> stopping{false};
  mutable std::mutex mutex;
  // Open connections and WebSocket sessions, guarded by mutex; each removes itself when it ends.
  std::map<const void*, std::weak_ptr<Closable>> connections;
};

// One HTTP connection over a plain TCP stream or a TLS one (Stream).
template <class Stream>
class Connection : public Closable, public std::enable_shared_from_this<Connection<Stream>> {
 public:
  template <class... TlsContext>
  Connection(tcp::socket socket, std::shared_ptr<HttpServer::Impl> server, TlsContext&... tls)
      : stream_(std::move(socket), tls...), server_(std::move(server)) {}
  ~Connection() override {
    const std::lock_guard lock(server_->mutex);
    server_->connections.erase(this);
  }

  void Start() {
    {
      const std::lock_guard lock(server_->mutex);
      server_->connections[this] = this->weak_from_this();
    }
    asio::dispatch(stream_.get_executor(), [self = this->shared_from_this()] {
      if constexpr (kTls) {
        self->busy_ = true;
        beast::get_lowest_layer(self->stream_)
            .expires_after(self->server_->options.request_timeout);
        self->stream_.async_handshake(asio::ssl::stream_base::server, [self](beast::error_code ec) {
          self->busy_ = false;
          if (ec) return self->Close();  // not TLS, or refused
          self->Read();
        });
      } else {
        self->Read();
      }
    });
  }

  // Closes the connection once the request in progress (if any) is answered.
  void Shutdown() override {
    asio::post(stream_.get_executor(), [self = this->shared_from_this()] {
      self->closing_ = true;
      if (!self->busy_) self->Close();
    });
  }

 private:
  void Read() {
    if (closing_) return Close();
    parser_.emplace();
    parser_->body_limit(server_->options.max_request_body_bytes);
    parser_->header_limit(kMaxHeaderBytes);
    beast::get_lowest_layer(stream_).expires_after(server_->options.request_timeout);
    http::async_read(
        stream_, buffer_, *parser_,
        [self = this->shared_from_this()](beast::error_code ec, size_t) { self->OnRead(ec); });
  }

  void OnRead(beast::error_code ec) {
    if (ec == http::error::end_of_stream || ec == beast::errc::operation_canceled ||
        ec == asio::error::operation_aborted || ec == beast::error::timeout) {
      return Close();
    }
    Request request;
    Response response;
    if (ec == http::error::body_limit) {
      request.version(11);
      response =
          ErrorResponse(request, http::status::payload_too_large, "TOO_LARGE",
                        "the request body exceeds " +
                            std::to_string(server_->options.max_request_body_bytes) + " bytes");
      response.keep_alive(false);
    } else if (ec == http::error::header_limit) {
      request.version(11);
      response = ErrorResponse(
          request, http::status::request_header_fields_too_large, "HEADERS_TOO_LARGE",
          "the request's headers exceed " + std::to_string(kMaxHeaderBytes) + " bytes");
      response.keep_alive(false);
    } else if (ec) {
      return Close();
    } else if (beast::websocket::is_upgrade(parser_->get())) {
      return Upgrade();
    } else {
      request = parser_->release();
      const auto state = server_->state();
      if (IsVisionRequest(request)) return RunOnVisionPool(std::move(request), state);
      response = HandleRequest(request, *state);
      if (request.method() == http::verb::head) response.body().clear();
    }
    Write(request, std::move(response));
  }

  // Vision work (POST /api/v1/locate) runs on the vision pool; the answer is written from the
  // connection's strand.
  void RunOnVisionPool(Request request, std::shared_ptr<const AppState> state) {
    busy_ = true;
    asio::post(server_->vision, [self = this->shared_from_this(), request = std::move(request),
                                 state = std::move(state)]() mutable {
      Response response;
      try {
        response = HandleVisionRequest(request, *state);
      } catch (const std::exception& e) {
        // A failure inside the vision code costs this request only.
        Log(LogLevel::kError, "vision request failed", {{"error", e.what()}});
        response = ErrorResponse(request, http::status::internal_server_error, "INTERNAL",
                                 "the request could not be processed");
      }
      asio::post(self->stream_.get_executor(),
                 [self, request = std::move(request), response = std::move(response)]() mutable {
                   self->Write(request, std::move(response));
                 });
    });
  }

  void Write(const Request& request, Response response) {
    if (closing_) response.keep_alive(false);
    busy_ = true;
    const auto res = std::make_shared<Response>(std::move(response));
    const std::string method(request.method_string());
    const std::string target(request.target());
    http::async_write(
        stream_, *res,
        [self = this->shared_from_this(), res, method, target](beast::error_code wec, size_t) {
          self->busy_ = false;
          Log(LogLevel::kDebug, "http",
              {{"method", method},
               {"path", target},
               {"status", static_cast<int>(res->result_int())}});
          if (wec || !res->keep_alive()) return self->Close();
          self->Read();
        });
  }

  // Hands the connection to a WebSocket session (only /api/v1/ws speaks WebSocket).
  void Upgrade() {
    Request request = parser_->release();
    const std::string_view target = request.target();
    if (target.substr(0, target.find('?')) != "/api/v1/ws") {
      auto res = std::make_shared<Response>(ErrorResponse(
          request, http::status::not_found, "NOT_FOUND", "WebSocket is served at /api/v1/ws"));
      res->keep_alive(false);
      busy_ = true;
      return http::async_write(stream_, *res, [self = this->shared_from_this(), res](auto, size_t) {
        self->busy_ = false;
        self->Close();
      });
    }
    const auto state = server_->state();
    if (server_->stopping || state->building == nullptr) {
      return Close();
    }
    std::weak_ptr<HttpServer::Impl> weak_server = server_;
    auto key = std::make_shared<const void*>(nullptr);
    auto session = StartWebSocketSession(std::move(stream_), std::move(request), server_->state,
                                         server_->vision, server_->ws_options, [weak_server, key] {
                                           if (auto s = weak_server.lock()) {
                                             const std::lock_guard lock(s->mutex);
                                             s->connections.erase(*key);
                                           }
                                         });
    *key = session.get();
    const std::lock_guard lock(server_->mutex);
    server_->connections[session.get()] = session;
  }

  void Close() {
    beast::error_code ignored;
    auto& socket = beast::get_lowest_layer(stream_).socket();
    socket.shutdown(tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
  }

  static constexpr bool kTls = !std::is_same_v<Stream, beast::tcp_stream>;
  Stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<HttpServer::Impl> server_;
  bool busy_ = false;
  bool closing_ = false;
};

void HttpServer::Impl::Accept() {
  acceptor.async_accept(
      asio::make_strand(io), [self = shared_from_this()](beast::error_code ec, tcp::socket socket) {
        if (self->stopping) return;
        if (!ec && self->tls) {
          std::make_shared<Connection<TlsStream>>(std::move(socket), self, *self->tls)->Start();
        } else if (!ec) {
          std::make_shared<Connection<beast::tcp_stream>>(std::move(socket), self)->Start();
        } else if (ec != asio::error::operation_aborted) {
          Log(LogLevel::kWarn, "accept failed", {{"error", ec.message()}});
        }
        self->Accept();
      });
}

HttpServer::HttpServer(asio::io_context& io, DaemonOptions options, StateProvider state,
                       asio::thread_pool& vision, const WsOptions& ws_options)
    : impl_(std::make_shared<Impl>(io, std::move(options), std::move(state), vision, ws_options)) {}

HttpServer::~HttpServer() { Stop(); }

std::optional<std::string> HttpServer::Start() {
  if (!impl_->options.tls_cert.empty()) {
    impl_->tls.emplace(asio::ssl::context::tls_server);
    if (auto bad = LoadTls(*impl_->tls, impl_->options.tls_cert, impl_->options.tls_key)) {
      impl_->tls.reset();
      return bad;
    }
  }
  const auto at = ParseListen(impl_->options.listen);
  if (!at) return "invalid listen address " + impl_->options.listen;
  beast::error_code ec;
  const auto address = asio::ip::make_address(at->host, ec);
  if (ec) return "invalid listen host \"" + at->host + "\": " + ec.message();
  const tcp::endpoint endpoint(address, at->port);
  auto& acc = impl_->acceptor;
  if (acc.open(endpoint.protocol(), ec); ec) return "cannot open socket: " + ec.message();
  if (acc.set_option(asio::socket_base::reuse_address(true), ec); ec) {
    return "cannot set SO_REUSEADDR: " + ec.message();
  }
  if (acc.bind(endpoint, ec); ec) {
    return "cannot listen on " + impl_->options.listen + ": " + ec.message();
  }
  if (acc.listen(asio::socket_base::max_listen_connections, ec); ec) {
    return "cannot listen on " + impl_->options.listen + ": " + ec.message();
  }
  impl_->Accept();
  return std::nullopt;
}

uint16_t HttpServer::port() const {
  beast::error_code ec;
  const auto endpoint = impl_->acceptor.local_endpoint(ec);
  return ec ? 0 : endpoint.port();
}

void HttpServer::Stop() {
  if (impl_->stopping.exchange(true)) return;
  asio::post(impl_->acceptor.get_executor(), [impl = impl_] {
    beast::error_code ignored;
    impl->acceptor.close(ignored);
  });
  std::vector<std::shared_ptr<Closable>> open;
  {
    const std::lock_guard lock(impl_->mutex);
    for (auto& [ptr, weak] : impl_->connections) {
      if (auto c = weak.lock()) open.push_back(std::move(c));
    }
  }
  for (auto& c : open) c->Shutdown();
}

size_t HttpServer::active_connections() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->connections.size();
}

}  // namespace camnav::server
