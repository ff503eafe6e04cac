// Prometheus metrics of camnavd: counters and histograms updated lock-free from any thread,
// rendered in the text exposition format for GET /metrics.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace camnav::server {

struct CameraStatus;

// A histogram of milliseconds with fixed buckets.
class LatencyHistogram {
 public:
  void Observe(double ms);
  // Lines of a histogram called `name` (with its HELP and TYPE lines).
  std::string Render(const std::string& name, const std::string& help) const;

  static constexpr std::array<double, 12> kBoundsMs = {5,   10,  25,  50,   75,   100,
                                                       150, 250, 500, 1000, 2500, 5000};

 private:
  std::array<std::atomic<int64_t>, kBoundsMs.size() + 1> counts_{};
  std::atomic<int64_t> sum_us_{0};
  std::atomic<int64_t> count_{0};
};

struct Metrics {
  std::atomic<int64_t> sessions_active{0};
  std::atomic<int64_t> sessions_total{0};
  std::atomic<int64_t> frames_received{0};
  std::atomic<int64_t> frames_processed{0};
  std::atomic<int64_t> frames_dropped{0};  // replaced by a newer frame before processing
  std::atomic<int64_t> client_errors{0};   // error messages sent to clients
  std::atomic<int64_t> http_requests{0};
  LatencyHistogram update_latency;    // frame received -> update sent
  LatencyHistogram locate_latency;    // features + localization of one frame
  LatencyHistogram track_latency;     // the odometry's per-frame tracking
  LatencyHistogram maintain_latency;  // new map points and local bundle adjustment, per frame

  std::string Render(const std::vector<CameraStatus>& cameras) const;
};

}  // namespace camnav::server
