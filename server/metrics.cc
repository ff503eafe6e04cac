#include "server/metrics.h"

#include <cmath>
#include <sstream>

#include "server/camera_ingest.h"

namespace camnav::server {
namespace {

std::string Number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// A label value in the exposition format: backslash, quote and newline escaped.
std::string Label(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

}  // namespace

void LatencyHistogram::Observe(double ms) {
  if (!std::isfinite(ms) || ms < 0) return;
  size_t i = 0;
  while (i < kBoundsMs.size() && ms > kBoundsMs[i]) ++i;
  counts_[i].fetch_add(1, std::memory_order_relaxed);
  sum_us_.fetch_add(static_cast<int64_t>(ms * 1000.0), std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
}

std::string LatencyHistogram::Render(const std::string& name, const std::string& help) const {
  std::ostringstream out;
  out << "# HELP " << name << " " << help << "\n# TYPE " << name << " histogram\n";
  int64_t cumulative = 0;
  for (size_t i = 0; i < kBoundsMs.size(); ++i) {
    cumulative += counts_[i].load(std::memory_order_relaxed);
    out << name << "_bucket{le=\"" << Number(kBoundsMs[i]) << "\"} " << cumulative << "\n";
  }
  cumulative += counts_[kBoundsMs.size()].load(std::memory_order_relaxed);
  out << name << "_bucket{le=\"+Inf\"} " << cumulative << "\n";
  out << name << "_sum " << Number(static_cast<double>(sum_us_.load()) / 1000.0) << "\n";
  out << name << "_count " << count_.load() << "\n";
  return out.str();
}

std::string Metrics::Render(const std::vector<CameraStatus>& cameras) const {
  std::ostringstream out;
  auto counter = [&](const char* name, const char* type, const char* help, int64_t value) {
    out << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n"
        << name << " " << value << "\n";
  };
  counter("camnav_sessions_active", "gauge", "WebSocket sessions open", sessions_active.load());
  counter("camnav_sessions_total", "counter", "WebSocket sessions started", sessions_total.load());
  counter("camnav_frames_received_total", "counter", "Phone frames received",
          frames_received.load());
  counter("camnav_frames_processed_total", "counter", "Phone frames processed",
          frames_processed.load());
  counter("camnav_frames_dropped_total", "counter",
          "Phone frames replaced by a newer one before processing", frames_dropped.load());
  counter("camnav_client_errors_total", "counter", "Error messages sent to clients",
          client_errors.load());
  counter("camnav_http_requests_total", "counter", "HTTP requests answered", http_requests.load());
  out << update_latency.Render("camnav_update_latency_ms",
                               "Phone frame received to update sent, milliseconds");
  out << locate_latency.Render("camnav_locate_latency_ms",
                               "Features and localization of one phone frame, milliseconds");
  out << track_latency.Render("camnav_track_latency_ms",
                              "Visual odometry tracking of one phone frame, milliseconds");
  out << maintain_latency.Render(
      "camnav_map_maintenance_ms",
      "New map points and local bundle adjustment after a frame's update, milliseconds");
  out << "# HELP camnav_camera_up 1 when the camera is online\n# TYPE camnav_camera_up gauge\n";
  for (const CameraStatus& c : cameras) {
    out << "camnav_camera_up{camera=\"" << Label(c.id) << "\"} "
        << (c.health == CameraHealth::kOnline ? 1 : 0) << "\n";
  }
  out << "# HELP camnav_camera_fps Frames kept per second\n# TYPE camnav_camera_fps gauge\n";
  for (const CameraStatus& c : cameras) {
    out << "camnav_camera_fps{camera=\"" << Label(c.id) << "\"} " << Number(c.fps) << "\n";
  }
  out << "# HELP camnav_camera_reconnects_total Reconnection attempts\n"
         "# TYPE camnav_camera_reconnects_total counter\n";
  for (const CameraStatus& c : cameras) {
    out << "camnav_camera_reconnects_total{camera=\"" << Label(c.id) << "\"} " << c.reconnects
        << "\n";
  }
  out << "# HELP camnav_camera_read_errors_total Failed or empty reads\n"
         "# TYPE camnav_camera_read_errors_total counter\n";
  for (const CameraStatus& c : cameras) {
    out << "camnav_camera_read_errors_total{camera=\"" << Label(c.id) << "\"} " << c.read_errors
        << "\n";
  }
  return out.str();
}

}  // namespace camnav::server
