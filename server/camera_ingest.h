// Camera ingest: one worker thread per camera reads its source (rtsp://, v4l2:, file:) through
// OpenCV's video I/O, keeps only the latest frame (at most the camera's fps), reconnects with
// jittered exponential backoff and never gives up, and reports its health. What a frame offers
// localization (CameraFrameFeatures) is computed once per frame, on the first request, and
// shared by every session.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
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
  // Network streams: opening, and one read. OpenCV 4.6 times the first read from the start of
  // the opening, so the read timeout must be the longer.
  std::chrono::milliseconds open_timeout{4000};
  std::chrono::milliseconds read_timeout{6000};
  std::chrono::milliseconds backoff_initial{500};
  std::chrono::milliseconds backoff_max{10000};
  // No frame for this long while connected: stalled.
  std::chrono::milliseconds stall_after{5000};
  // file: sources play at the camera's fps and start again at their end (simulated cameras).
  bool loop_files = true;
  // While sessions ask for a camera's features (within demand_window), its worker prepares a
  // new frame's features itself, at most once per prepare_interval, so that sessions never
  // wait for them; without demand nothing is prepared.
  std::chrono::milliseconds prepare_interval{1000};
  std::chrono::milliseconds demand_window{10000};

  std::optional<std::string> Check() const;
};

// online: frames arrive; stalled: the source is there but gives no frame (connected without a
// frame for stall_after, or its opening timed out); offline: it cannot be opened.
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
  // `methods` say what Prepared() computes for localization.
  CameraIngest(std::shared_ptr<const Building> building, size_t camera, IngestOptions options,
               LocateOptions locate, std::vector<LocateMethod> methods);
  ~CameraIngest();
  CameraIngest(const CameraIngest&) = delete;
  CameraIngest& operator=(const CameraIngest&) = delete;

  void Start();
  // Asks the worker to stop, without waiting.
  void RequestStop();
  // Stops the worker and waits for it until `deadline`. A worker still blocked in a read of
  // its source then (at most the read timeout) is left to end on its own: it owns what it uses.
  void Stop(std::chrono::steady_clock::time_point deadline);

  CameraStatus Status() const;
  // The features of the latest prepared frame (at most prepare_interval older than the latest
  // frame); computed here only when there is none yet or it is older than the stall time.
  // Null before the first frame, and when the latest frame is older than the stall time.
  std::shared_ptr<const CameraFrameFeatures> Prepared();
  // The latest frame itself (BGR), for thumbnails; empty before the first.
  cv::Mat LatestFrame() const;

  size_t camera() const;

  struct State;  // what the worker shares with the readers

 private:
  std::shared_ptr<State> state_;
  std::thread worker_;
};

// Every camera of one building version.
class CameraSet {
 public:
  CameraSet(std::shared_ptr<const Building> building, const IngestOptions& options,
            const LocateOptions& locate, const std::vector<LocateMethod>& methods);
  void Start();
  // Asks every camera's worker to stop, without waiting.
  void RequestStop();
  // Stops every camera; waits at most `wait` for workers blocked in a read.
  void Stop(std::chrono::milliseconds wait = std::chrono::milliseconds(1500));
  std::vector<CameraStatus> Status() const;
  // The prepared latest frames of the cameras that have a fresh one.
  std::vector<std::shared_ptr<const CameraFrameFeatures>> Prepared();
  // Camera `camera`'s latest frame as a JPEG at most `max_width` pixels wide (an admin's
  // thumbnail: made on request, never stored); empty before its first frame.
  std::string Thumbnail(size_t camera, int max_width = 480) const;
  const Building& building() const { return *building_; }

 private:
  std::shared_ptr<const Building> building_;
  std::vector<std::unique_ptr<CameraIngest>> ingests_;
};

}  // namespace camnav::server
