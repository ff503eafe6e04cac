// Camera ingest: one worker thread per camera reads its source (rtsp://, v4l2:, file:) through
// OpenCV's video I/O, keeps only the latest frame (at most the camera's fps), reconnects with
// jittered exponential backoff and never gives up, and reports its health. What a frame offers
// localization (CameraFrameFeatures) is computed once per frame, on the first request, and
// shared by every session.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/locate/camera_frame.h"
#include "core/locate/fix.h"

namespace camnav::server {

struct IngestOptions {
  std::chrono::milliseconds open_timeout{4000};  // network streams: opening
  std::chrono::milliseconds read_timeout{3000};  // network streams: one read
  std::chrono::milliseconds backoff_initial{500};
  std::chrono::milliseconds backoff_max{10000};
  // No frame for this long while connected: stalled.
  std::chrono::milliseconds stall_after{5000};
  // file: sources play at the camera's fps and start again at their end (simulated cameras).
  bool loop_files = true;

  std::optional<std::string> Check() const;
};

enum class CameraHealth { kOffline, kOnline, kStalled };
const char* CameraHealthName(CameraHealth health);  // offline, online, stalled

struct CameraStatus {
  std::string id;
  CameraHealth health = CameraHealth::kOffline;
  double fps = 0.0;                        // frames kept per second, recently
  std::optional<double> last_frame_age_s;  // none before the first frame
  int64_t frames = 0;                      // kept since start
  int64_t reconnects = 0;                  // connection attempts after the first
  int64_t read_errors = 0;                 // reads that failed or gave an empty frame
  std::string last_error;                  // never holds credentials
};

class CameraIngest {
 public:
  // `building` must outlive the worker (the caller holds it); `methods` say what to prepare.
  CameraIngest(std::shared_ptr<const Building> building, size_t camera, IngestOptions options,
               LocateOptions locate, std::vector<LocateMethod> methods);
  ~CameraIngest();
  CameraIngest(const CameraIngest&) = delete;
  CameraIngest& operator=(const CameraIngest&) = delete;

  void Start();
  // Asks the worker to stop, without waiting.
  void RequestStop();
  // Stops the worker; returns once it has ended (at most about one read timeout).
  void Stop();

  CameraStatus Status() const;
  // The latest frame's features; computed here on the first call for each new frame (callers
  // for the same frame wait for one computation). Null before the first frame, and when the
  // latest frame is older than the stall time.
  std::shared_ptr<const CameraFrameFeatures> Prepared();
  // The latest frame itself (BGR), for thumbnails; empty before the first.
  cv::Mat LatestFrame() const;

  size_t camera() const { return camera_; }

 private:
  void Run();
  bool Sleep(std::chrono::milliseconds duration);  // false when stopping
  // Makes `image` the latest frame (or, for a still image, refreshes its time); false when its
  // size is not the camera's.
  bool Keep(const cv::Mat& image, bool same_as_before);

  std::shared_ptr<const Building> building_;
  size_t camera_;
  IngestOptions options_;
  LocateOptions locate_;
  std::vector<LocateMethod> methods_;

  std::atomic<bool> stop_{false};
  std::thread worker_;
  mutable std::mutex stop_mutex_;
  std::condition_variable stop_cv_;

  mutable std::mutex mutex_;  // guards everything below
  cv::Mat frame_;
  int64_t frame_seq_ = 0;
  std::chrono::steady_clock::time_point frame_time_;
  std::chrono::steady_clock::time_point connected_at_;
  bool connected_ = false;
  CameraStatus status_;
  std::deque<std::chrono::steady_clock::time_point> recent_;  // kept frames' times, last 5 s

  std::mutex prepare_mutex_;  // one preparation at a time
  std::shared_ptr<const CameraFrameFeatures> prepared_;
  int64_t prepared_seq_ = -1;
};

// Every camera of one building version.
class CameraSet {
 public:
  CameraSet(std::shared_ptr<const Building> building, const IngestOptions& options,
            const LocateOptions& locate, const std::vector<LocateMethod>& methods);
  void Start();
  void Stop();
  std::vector<CameraStatus> Status() const;
  // The prepared latest frames of the cameras that have a fresh one.
  std::vector<std::shared_ptr<const CameraFrameFeatures>> Prepared();
  const Building& building() const { return *building_; }

 private:
  std::shared_ptr<const Building> building_;
  std::vector<std::unique_ptr<CameraIngest>> ingests_;
};

}  // namespace camnav::server
