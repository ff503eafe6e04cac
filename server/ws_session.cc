#include "server/ws_session.h"

#include <deque>
#include <optional>
#include <sstream>
#include <string>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core/buffers_to_string.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <nlohmann/json.hpp>

#include "config/building_json.h"
#include "config/nav_json.h"
#include "media/camera_source.h"
#include "server/camera_ingest.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/semantic_store.h"
#include "server/session_registry.h"
#include "server/storage.h"

namespace camnav::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

// A rate for messages: "20", "7.5".
std::string Rate(double per_s) {
  std::ostringstream out;
  out << per_s;
  return out.str();
}

double MsSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// At most `rate` events per second, in bursts of up to `rate` (a token bucket).
class RateLimit {
 public:
  explicit RateLimit(double rate) : rate_(rate), tokens_(rate) {}
  bool Allow() {
    const auto now = Clock::now();
    tokens_ = std::min(rate_, tokens_ + rate_ * std::chrono::duration<double>(now - last_).count());
    last_ = now;
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

 private:
  double rate_;
  double tokens_;
  Clock::time_point last_ = Clock::now();
};

// One phone frame as received, before decoding.
struct FrameMessage {
  std::string jpeg;
  double t_s = 0.0;
  std::optional<Eigen::Vector3d> gravity;
  std::optional<Eigen::Vector4d> attitude;
  std::optional<double> steps;
  Clock::time_point received;
};

// Over a plain TCP stream or a TLS one (Stream).
template <class Stream>
class WsSession : public Closable, public std::enable_shared_from_this<WsSession<Stream>> {
 public:
  WsSession(Stream stream, std::function<std::shared_ptr<const AppState>()> provider,
            asio::thread_pool& vision, const WsOptions& options, std::function<void()> on_end)
      : ws_(std::move(stream)),
        provider_(std::move(provider)),
        state_(provider_()),
        vision_(vision),
        options_(options),
        on_end_(std::move(on_end)),
        frame_rate_(options.max_frames_per_s),
        text_rate_(options.max_texts_per_s) {
    summary_.id = NewSessionId();
  }

  ~WsSession() override {
    Record(true);
    MergeSemanticMap();
    if (state_->sessions && session_) state_->sessions->Remove(summary_.id);
    if (state_->metrics && session_) state_->metrics->sessions_active.fetch_sub(1);
    if (on_end_) on_end_();
  }

  void Start(Request upgrade) {
    ws_.set_option(
        websocket::stream_base::timeout{options_.handshake_timeout, options_.idle_timeout, true});
    ws_.read_message_max(options_.max_message_bytes);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(beast::http::field::server, "camnavd"); }));
    auto request = std::make_shared<Request>(std::move(upgrade));
    ws_.async_accept(*request, [self = this->shared_from_this(), request](beast::error_code ec) {
      if (ec) return;  // the handshake failed: nothing to close
      self->Read();
    });
  }

  void Shutdown() override {
    asio::post(ws_.get_executor(), [self = this->shared_from_this()] {
      self->closing_ = true;
      if (!self->busy_) self->Close(websocket::close_code::going_away, "the server is stopping");
    });
  }

 private:
  void Read() {
    ws_.async_read(buffer_, [self = this->shared_from_this()](beast::error_code ec, size_t) {
      self->OnRead(ec);
    });
  }

  void OnRead(beast::error_code ec) {
    if (ec) return;  // closed, timed out, too big (Beast answered 1009), or a protocol error
    const std::string data = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    if (ws_.got_text()) {
      OnText(data);
    } else {
      OnBinary(data);
    }
    if (!closed_) Read();
  }

  void OnText(const std::string& text) {
    if (!text_rate_.Allow()) {
      return Error("RATE_LIMITED",
                   "more than " + Rate(options_.max_texts_per_s) + " text messages per second");
    }
    const json j = json::parse(text, nullptr, false);
    if (j.is_discarded()) return Error("BAD_JSON", "the message is not JSON");
    if (!j.is_object() || !j.contains("type") || !j["type"].is_string()) {
      return Error("BAD_MESSAGE", "a message must be an object with a string \"type\"");
    }
    const std::string type = j["type"];
    if (type == "hello") return OnHello(j);
    if (type == "to") {
      if (!session_) return Error("NOT_STARTED", "send hello first");
      if (!j.contains("to") || !j["to"].is_string()) {
        return Error("BAD_MESSAGE", "\"to\" must be a string");
      }
      return SetDestination(j["to"]);
    }
    Error("UNKNOWN_TYPE", "unknown message type \"" + type + "\" (hello, to)");
  }

  void OnHello(const json& j) {
    if (session_) return Error("ALREADY_STARTED", "this session has already said hello");
    const Building& b = *state_->building;
    if (j.contains("building") && (!j["building"].is_string() || j["building"] != b.id())) {
      return Error("WRONG_BUILDING",
                   "this server serves building \"" + b.id() + "\", not " + j["building"].dump());
    }
    if (!j.contains("intrinsics")) {
      return Error("BAD_INTRINSICS", "hello needs the phone camera's \"intrinsics\"");
    }
    std::vector<config::Problem> problems;
    const auto k = config::IntrinsicsFromJson(j["intrinsics"], "/intrinsics", problems);
    if (!k) {
      return Error("BAD_INTRINSICS", problems.empty() ? "invalid" : problems[0].ToString());
    }
    if (j.contains("to") && !j["to"].is_null() && !j["to"].is_string()) {
      return Error("BAD_MESSAGE", "\"to\" must be a string");
    }
    const auto graph = state_->graph ? state_->graph : std::make_shared<const RouteGraph>(b);
    session_ = std::make_shared<Session>(state_->building, graph, *k, options_.session);
    intrinsics_ = *k;
    if (state_->metrics) {
      state_->metrics->sessions_active.fetch_add(1);
      state_->metrics->sessions_total.fetch_add(1);
    }
    Send({{"type", "welcome"}, {"session", summary_.id}, {"building", b.id()}});
    Log(LogLevel::kInfo, "session started", {{"session", summary_.id}});
    if (j.contains("to") && j["to"].is_string()) SetDestination(j["to"]);
    PublishSummary();
  }

  void SetDestination(const std::string& query) {
    const Destination d = FindDestination(*state_->building, query);
    if (!d.landmark) return Error("UNKNOWN_DESTINATION", UnknownPlaceMessage(query, d));
    pending_to_ = query;  // applied by the next frame's job, which owns the session
    destination_query_ = query;
    summary_.destination = state_->building->landmarks()[*d.landmark].id;
    consecutive_errors_ = 0;
  }

  void OnBinary(const std::string& data) {
    if (!session_) return Error("NOT_STARTED", "send hello before frames");
    if (state_->metrics) state_->metrics->frames_received.fetch_add(1);
    if (data.size() < 4) return Error("BAD_FRAME", "a frame starts with a 4-byte header length");
    const auto byte = [&](size_t i) {
      return static_cast<uint32_t>(static_cast<uint8_t>(data[i]));
    };
    const uint32_t n = (byte(0) << 24) | (byte(1) << 16) | (byte(2) << 8) | byte(3);
    if (n > data.size() - 4) {
      return Error("BAD_FRAME", "the header length " + std::to_string(n) + " exceeds the message");
    }
    const json header = json::parse(data.begin() + 4, data.begin() + 4 + n, nullptr, false);
    if (header.is_discarded() || !header.is_object()) {
      return Error("BAD_FRAME", "the frame header is not a JSON object");
    }
    FrameMessage frame;
    frame.received = Clock::now();
    if (header.contains("t")) {
      if (!header["t"].is_number()) return Error("BAD_FRAME", "\"t\" must be milliseconds");
      frame.t_s = header["t"].get<double>() / 1000.0;
      if (!std::isfinite(frame.t_s)) return Error("BAD_FRAME", "\"t\" must be finite");
    } else {
      frame.t_s = std::chrono::duration<double>(frame.received - started_at_).count();
    }
    PhoneFrame sensors;
    if (const auto bad = config::ReadPhoneSensors(header, sensors)) {
      return Error(bad->Code(), bad->message);
    }
    frame.gravity = sensors.gravity_in_phone;
    frame.attitude = sensors.attitude;
    frame.steps = sensors.steps;
    frame.jpeg = data.substr(4 + n);
    const auto size = media::JpegSize(frame.jpeg);
    if (!size) return Error("BAD_JPEG", "the frame's image is not a JPEG");
    if (size->first != intrinsics_.width || size->second != intrinsics_.height) {
      return Error("SIZE_MISMATCH", "the JPEG is " + std::to_string(size->first) + "x" +
                                        std::to_string(size->second) + ", the intrinsics say " +
                                        std::to_string(intrinsics_.width) + "x" +
                                        std::to_string(intrinsics_.height));
    }
    if (!frame_rate_.Allow()) {
      ++dropped_;
      if (state_->metrics) state_->metrics->frames_dropped.fetch_add(1);
      if (Clock::now() - last_rate_error_ > std::chrono::seconds(1)) {
        last_rate_error_ = Clock::now();
        Error("RATE_LIMITED", "more than " + Rate(options_.max_frames_per_s) +
                                  " frames per second: frames dropped");
      }
      return;
    }
    consecutive_errors_ = 0;
    if (busy_) {
      if (waiting_) {
        ++dropped_;
        if (state_->metrics) state_->metrics->frames_dropped.fetch_add(1);
      }
      waiting_ = std::move(frame);
      return;
    }
    Process(std::move(frame));
  }

  // Decodes and processes one frame on the vision pool; the update comes back to the strand.
  void Process(FrameMessage frame) {
    busy_ = true;
    // A new building version: go on with it (locating again, the same destination).
    if (auto now = provider_(); now && now != state_ && now->building) {
      const bool same_building = now->building == state_->building;
      if (!same_building) MergeSemanticMap();  // into the version it was made in
      state_ = std::move(now);
      if (!same_building) {
        session_ = std::make_shared<Session>(state_->building, state_->graph, intrinsics_,
                                             options_.session);
        if (destination_query_) pending_to_ = destination_query_;
      }
    }
    auto to = std::move(pending_to_);
    pending_to_.reset();
    asio::post(vision_, [self = this->shared_from_this(), frame = std::move(frame), to]() mutable {
      json out;
      std::string code, message;
      cv::Mat image;
      if (const auto bad = media::DecodeJpeg(frame.jpeg, image, self->options_.max_jpeg_pixels)) {
        code = "BAD_JPEG";
        message = *bad;
      } else {
        // A failure inside the vision code (a library's assertion) costs this frame only: the
        // client is told, the daemon and the other sessions go on.
        try {
          if (to) self->session_->SetDestination(*to);  // checked on the strand already
          std::vector<std::shared_ptr<const CameraFrameFeatures>> cameras;
          if (self->state_->cameras) cameras = self->state_->cameras->Prepared();
          FrameRefs refs;
          for (const auto& c : cameras) refs.push_back(c.get());
          const NavUpdate u = self->session_->Process(
              PhoneFrame{frame.t_s, image, frame.gravity, frame.attitude, frame.steps}, refs);
          out = config::NavUpdateJson(*self->state_->building, u);
          if (self->state_->metrics) {
            // Frames the map placed alone did not try the cameras.
            if (u.fix) self->state_->metrics->locate_latency.Observe(u.features_ms + u.locate_ms);
            self->state_->metrics->track_latency.Observe(u.track_ms);
          }
        } catch (const std::exception& e) {
          code = "INTERNAL";
          message = "this frame could not be processed";
          Log(LogLevel::kError, "frame processing failed",
              {{"session", self->summary_.id}, {"error", e.what()}});
        }
      }
      asio::post(self->ws_.get_executor(),
                 [self, out = std::move(out), code, message, received = frame.received]() mutable {
                   self->OnProcessed(std::move(out), code, message, received);
                 });
      // The odometry's heavier work once the update is on its way; the next frame waits for it.
      if (code.empty()) try {
          const MaintenanceStats m = self->session_->Maintain();
          if (self->state_->metrics && m.ms > 0)
            self->state_->metrics->maintain_latency.Observe(m.ms);
          // The session's map points into the building's semantic map, every 10 s (here, where
          // no other work of the session runs) and when the session ends.
          if (Clock::now() - self->last_semantic_merge_ > std::chrono::seconds(10)) {
            self->MergeSemanticMap();
          }
        } catch (const std::exception& e) {
          Log(LogLevel::kError, "map upkeep failed",
              {{"session", self->summary_.id}, {"error", e.what()}});
        }
      asio::post(self->ws_.get_executor(), [self] { self->OnIdle(); });
    });
  }

  void OnProcessed(json update, const std::string& code, const std::string& message,
                   Clock::time_point received) {
    if (!code.empty()) {
      Error(code, message);
    } else {
      update["type"] = "update";
      update["dropped"] = dropped_;
      dropped_total_ += dropped_;
      dropped_ = 0;
      const double latency = MsSince(received);
      update["latency_ms"] = latency;
      if (state_->metrics) {
        state_->metrics->frames_processed.fetch_add(1);
        state_->metrics->update_latency.Observe(latency);
      }
      summary_.state = update["state"];
      summary_.area = update["area"].is_string() ? update["area"].get<std::string>() : "";
      ++summary_.frames;
      TrackPoint point;
      point.t_s = update["t"].get<double>();
      point.state = summary_.state;
      if (update["position"].is_array() && update["floor"].is_string()) {
        point.floor = update["floor"].get<std::string>();
        point.x = update["position"][0].get<double>();
        point.y = update["position"][1].get<double>();
      }
      track_.push_back(std::move(point));
      Record(false);
      Send(update);
      PublishSummary();
    }
  }

  // The session is free again: the next waiting frame, or the close the server asked for.
  void OnIdle() {
    busy_ = false;
    if (closing_) return Close(websocket::close_code::going_away, "the server is stopping");
    if (waiting_ && !closed_) {
      FrameMessage next = std::move(*waiting_);
      waiting_.reset();
      Process(std::move(next));
    }
  }

  // The summary and the trajectory so far, to storage: at the first update, then every 2 s (or
  // 50 points), and at the end.
  void Record(bool final) {
    if (!session_ || !state_->writer) return;
    const auto now = Clock::now();
    if (!final && track_.size() < 50 && now - last_record_ < std::chrono::seconds(2)) return;
    last_record_ = now;
    auto points = std::make_shared<std::vector<TrackPoint>>(std::move(track_));
    track_.clear();
    state_->writer->Post([id = summary_.id, version = state_->building_version,
                          state = summary_.state, frames = summary_.frames,
                          points](Storage& storage) {
      std::string error;
      if (!storage.RecordSession(id, version, state, frames, *points, error)) {
        Log(LogLevel::kWarn, "cannot record a session", {{"session", id}, {"error", error}});
      }
    });
  }

  // Adds this session's semantic map to its building version's; the new points to storage.
  void MergeSemanticMap() {
    last_semantic_merge_ = Clock::now();
    // (Before a building switch replaces session_, Process merges it into its own version.)
    if (!session_ || !state_->semantic) return;
    auto added = std::make_shared<std::vector<StoredPoint>>(
        state_->semantic->Merge(session_->semantic_map()));
    if (added->empty() || !state_->writer || state_->building_version <= 0) return;
    state_->writer->Post([version = state_->building_version, added](Storage& storage) {
      std::string error;
      if (!storage.AddSemanticPoints(version, *added, error)) {
        Log(LogLevel::kWarn, "cannot store semantic points", {{"error", error}});
      }
    });
  }

  void PublishSummary() {
    summary_.dropped = dropped_total_ + dropped_;
    if (state_->sessions) state_->sessions->Put(summary_);
  }

  void Error(const std::string& code, const std::string& message) {
    if (state_->metrics) state_->metrics->client_errors.fetch_add(1);
    Send({{"type", "error"}, {"code", code}, {"message", message}});
    if (++consecutive_errors_ > options_.max_consecutive_errors) {
      Close(websocket::close_code::policy_error, "too many bad messages");
    }
  }

  void Send(const json& message) {
    if (closed_) return;
    outbox_.push_back(message.dump());
    if (!writing_) WriteNext();
  }

  void WriteNext() {
    if (outbox_.empty() || closed_) {
      writing_ = false;
      if (close_after_write_) DoClose();
      return;
    }
    writing_ = true;
    ws_.text(true);
    ws_.async_write(asio::buffer(outbox_.front()),
                    [self = this->shared_from_this()](beast::error_code ec, size_t) {
                      self->outbox_.pop_front();
                      if (ec) {
                        self->closed_ = true;
                        self->writing_ = false;
                        return;
                      }
                      self->WriteNext();
                    });
  }

  // Closes after the messages already queued are written.
  void Close(websocket::close_code code, const std::string& reason) {
    if (closed_ || close_after_write_) return;
    close_reason_ = websocket::close_reason(code, reason);
    close_after_write_ = true;
    if (!writing_) DoClose();
  }

  void DoClose() {
    if (closed_) return;
    closed_ = true;
    ws_.async_close(close_reason_, [self = this->shared_from_this()](beast::error_code) {});
  }

  websocket::stream<Stream> ws_;
  beast::flat_buffer buffer_;
  std::function<std::shared_ptr<const AppState>()> provider_;
  std::shared_ptr<const AppState> state_;  // as of the last frame
  asio::thread_pool& vision_;
  WsOptions options_;
  std::function<void()> on_end_;
  RateLimit frame_rate_;
  RateLimit text_rate_;
  Clock::time_point started_at_ = Clock::now();
  Clock::time_point last_rate_error_{};

  std::shared_ptr<Session> session_;  // used by one vision job at a time
  Intrinsics intrinsics_;
  SessionSummary summary_;
  std::optional<std::string> pending_to_;
  std::optional<std::string> destination_query_;
  std::optional<FrameMessage> waiting_;
  bool busy_ = false;
  int64_t dropped_ = 0;  // since the last update
  int64_t dropped_total_ = 0;
  int consecutive_errors_ = 0;

  std::vector<TrackPoint> track_;    // not yet recorded
  Clock::time_point last_record_{};  // the first update is recorded at once
  Clock::time_point last_semantic_merge_ = Clock::now();

  std::deque<std::string> outbox_;
  bool writing_ = false;
  bool closing_ = false;
  bool close_after_write_ = false;
  bool closed_ = false;
  websocket::close_reason close_reason_;
};

}  // namespace

std::optional<std::string> WsOptions::Check() const {
  if (max_message_bytes < 1024) return "max_message_bytes must be >= 1024";
  if (max_jpeg_pixels <= 0) return "max_jpeg_pixels must be > 0";
  if (!(max_frames_per_s > 0) || !(max_texts_per_s > 0)) return "rates must be > 0";
  if (max_consecutive_errors < 1) return "max_consecutive_errors must be >= 1";
  if (idle_timeout.count() <= 0 || handshake_timeout.count() <= 0) return "timeouts must be > 0";
  return session.Check();
}

namespace {

template <class Stream>
std::shared_ptr<Closable> Start(Stream stream, Request upgrade,
                                std::function<std::shared_ptr<const AppState>()> state,
                                asio::thread_pool& vision, const WsOptions& options,
                                std::function<void()> on_end) {
  beast::get_lowest_layer(stream).expires_never();  // the WebSocket has its own timeouts
  auto session = std::make_shared<WsSession<Stream>>(std::move(stream), std::move(state), vision,
                                                     options, std::move(on_end));
  session->Start(std::move(upgrade));
  return session;
}

}  // namespace

std::shared_ptr<Closable> StartWebSocketSession(
    beast::tcp_stream stream, Request upgrade,
    std::function<std::shared_ptr<const AppState>()> state, asio::thread_pool& vision,
    const WsOptions& options, std::function<void()> on_end) {
  return Start(std::move(stream), std::move(upgrade), std::move(state), vision, options,
               std::move(on_end));
}

std::shared_ptr<Closable> StartWebSocketSession(
    TlsStream stream, Request upgrade, std::function<std::shared_ptr<const AppState>()> state,
    asio::thread_pool& vision, const WsOptions& options, std::function<void()> on_end) {
  return Start(std::move(stream), std::move(upgrade), std::move(state), vision, options,
               std::move(on_end));
}

}  // namespace camnav::server
