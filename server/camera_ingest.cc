#include "server/camera_ingest.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <random>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "media/camera_source.h"
#include "server/log.h"

namespace camnav::server {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

std::optional<std::string> IngestOptions::Check() const {
  if (open_timeout.count() <= 0 || read_timeout.count() <= 0) return "timeouts must be > 0";
  if (read_timeout < open_timeout) return "read_timeout must be >= open_timeout";
  if (backoff_initial.count() <= 0 || backoff_max < backoff_initial) {
    return "backoff_initial must be > 0 and <= backoff_max";
  }
  if (stall_after.count() <= 0) return "stall_after must be > 0";
  if (prepare_interval.count() < 0 || demand_window.count() <= 0) {
    return "prepare_interval must be >= 0 and demand_window > 0";
  }
  return std::nullopt;
}

const char* CameraHealthName(CameraHealth health) {
  switch (health) {
    case CameraHealth::kOnline:
      return "online";
    case CameraHealth::kStalled:
      return "stalled";
    case CameraHealth::kOffline:
      return "offline";
  }
  return "offline";
}

struct CameraIngest::State {
  State(std::shared_ptr<const Building> b, size_t cam, IngestOptions opts, LocateOptions loc,
        std::vector<LocateMethod> m)
      : building(std::move(b)),
        camera(cam),
        options(opts),
        locate(std::move(loc)),
        methods(std::move(m)) {
    status.id = building->cameras()[camera].id;
  }

  void Run();
  bool Sleep(milliseconds duration);  // false when stopping
  // Makes `image` the latest frame (or, for a still image, refreshes its time); false when its
  // size is not the camera's.
  bool Keep(const cv::Mat& image, bool same_as_before);
  void SetError(const std::string& error, bool count) {
    const std::lock_guard lock(mutex);
    status.last_error = error;
    if (count) ++status.read_errors;
  }
  void SetConnected(bool value) {
    const std::lock_guard lock(mutex);
    connected = value;
    if (value) connected_at = Clock::now();
  }

  const std::shared_ptr<const Building> building;
  const size_t camera;
  const IngestOptions options;
  const LocateOptions locate;
  const std::vector<LocateMethod> methods;

  std::atomic<bool> stop{false};
  std::mutex stop_mutex;
  std::condition_variable stop_cv;  // wakes sleeps on stop; signals `done`
  bool done = false;                // the worker has ended (under stop_mutex)

  mutable std::mutex mutex;  // guards everything below
  cv::Mat frame;
  int64_t frame_seq = 0;
  Clock::time_point frame_time;
  Clock::time_point connected_at;
  bool connected = false;
  // The last opening failed only at its timeout: the peer is there but does not answer.
  bool open_timed_out = false;
  CameraStatus status;
  std::deque<Clock::time_point> recent;  // kept frames' times, last 5 s

  // Prepares the latest frame when sessions want it and the prepared one is old enough.
  void PrepareIfWanted();
  // Prepares the latest frame now (under prepare_mutex).
  void PrepareLatest();

  std::atomic<int64_t> demand_ns{-1};  // steady-clock time of the last Prepared() call
  std::mutex prepare_mutex;            // one preparation at a time; guards the three below
  std::shared_ptr<const CameraFrameFeatures> prepared;
  int64_t prepared_seq = -1;
  Clock::time_point prepared_frame_time;
};

void CameraIngest::State::PrepareLatest() {
  cv::Mat latest;
  int64_t seq = 0;
  Clock::time_point time;
  {
    const std::lock_guard lock(mutex);
    if (frame.empty()) return;
    latest = frame;
    seq = frame_seq;
    time = frame_time;
  }
  if (seq == prepared_seq) {
    prepared_frame_time = time;  // a still image kept fresh
    return;
  }
  prepared = std::make_shared<const CameraFrameFeatures>(
      PrepareCameraFrame(*building, camera, latest, locate, methods));
  prepared_seq = seq;
  prepared_frame_time = time;
}

void CameraIngest::State::PrepareIfWanted() {
  const auto now = Clock::now();
  const int64_t demand = demand_ns.load();
  if (demand < 0 ||
      now.time_since_epoch() - std::chrono::nanoseconds(demand) > options.demand_window) {
    return;
  }
  const std::lock_guard lock(prepare_mutex);
  if (prepared && now - prepared_frame_time < options.prepare_interval) return;
  PrepareLatest();
}

bool CameraIngest::State::Sleep(milliseconds duration) {
  std::unique_lock lock(stop_mutex);
  return !stop_cv.wait_for(lock, duration, [this] { return stop.load(); });
}

bool CameraIngest::State::Keep(const cv::Mat& image, bool same_as_before) {
  const Intrinsics& k = building->cameras()[camera].intrinsics;
  const std::lock_guard lock(mutex);
  if (image.cols != k.width || image.rows != k.height) {
    ++status.read_errors;
    status.last_error = "frames are " + std::to_string(image.cols) + "x" +
                        std::to_string(image.rows) + ", the camera's intrinsics say " +
                        std::to_string(k.width) + "x" + std::to_string(k.height);
    return false;
  }
  if (!same_as_before) {
    frame = image;
    ++frame_seq;
  }
  frame_time = Clock::now();
  ++status.frames;
  status.last_error.clear();
  recent.push_back(frame_time);
  const auto since = frame_time - std::chrono::seconds(5);
  while (!recent.empty() && recent.front() < since) recent.pop_front();
  return true;
}

void CameraIngest::State::Run() {
  const Camera& cam = building->cameras()[camera];
  const bool is_file = cam.source.rfind("file:", 0) == 0;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / std::max(0.01, cam.fps)));
  std::mt19937_64 rng(std::random_device{}());
  int failures = 0;  // consecutive connections that gave no frame
  bool first = true;
  media::SourceOptions source_options;
  source_options.open_timeout = options.open_timeout;
  source_options.read_timeout = options.read_timeout;

  while (!stop) {
    if (!first) {
      const std::lock_guard lock(mutex);
      ++status.reconnects;
    }
    first = false;
    int64_t kept = 0;
    if (media::IsStillImage(cam.source)) {
      // One image stands for the camera: read once, kept fresh at the camera's rate.
      const cv::Mat still = media::ReadStill(cam.source);
      if (!still.empty()) {
        SetConnected(true);
        for (bool same = false; !stop; same = true) {
          Keep(still, same);
          PrepareIfWanted();
          if (!Sleep(std::chrono::duration_cast<milliseconds>(period))) break;
        }
        break;
      }
      SetError("cannot read the image", true);
    } else {
      cv::VideoCapture capture;
      const auto open_start = Clock::now();
      const auto error = media::OpenSource(cam.source, capture, source_options);
      {
        const std::lock_guard lock(mutex);
        open_timed_out = error && Clock::now() - open_start >= options.open_timeout * 9 / 10;
      }
      if (error) {
        SetError(open_timed_out ? *error + " (no answer within the open timeout)" : *error, false);
      } else {
        SetConnected(true);
        Log(LogLevel::kInfo, "camera connected",
            {{"camera", cam.id},
             {"source", cam.source_redacted},
             {"open_s", std::round(Seconds(Clock::now() - open_start) * 1000.0) / 1000.0}});
        auto next_keep = Clock::now();
        cv::Mat image;
        while (!stop) {
          // Files are read at the camera's rate; streams as they come, kept at that rate.
          if (is_file) {
            const auto wait = next_keep - Clock::now();
            if (wait > Clock::duration::zero() &&
                !Sleep(std::chrono::duration_cast<milliseconds>(wait) + milliseconds(1))) {
              break;
            }
          }
          bool ok = false;
          try {
            ok = capture.grab();
            const auto now = Clock::now();
            if (ok && now >= next_keep) {
              ok = capture.retrieve(image) && !image.empty();
              if (ok && Keep(image.clone(), false)) {
                ++kept;
                next_keep = std::max(next_keep + period, now);
                PrepareIfWanted();
              }
            }
          } catch (const cv::Exception& e) {
            SetError("OpenCV: " + std::string(e.what()), false);
            ok = false;
          }
          if (!ok) {
            if (is_file && options.loop_files && kept > 0) break;  // the end: start again
            SetError("the stream ended or timed out", true);
            break;
          }
        }
        SetConnected(false);
        if (!stop && !(is_file && kept > 0)) {
          Log(LogLevel::kWarn, "camera disconnected",
              {{"camera", cam.id}, {"source", cam.source_redacted}});
        }
      }
    }
    if (stop) break;
    if (is_file && kept > 0 && options.loop_files) {
      failures = 0;
      continue;  // a file that played: play it again at once
    }
    failures = kept > 0 ? 0 : failures + 1;
    // Jittered exponential backoff, capped, forever.
    const double base = std::min<double>(static_cast<double>(options.backoff_max.count()),
                                         static_cast<double>(options.backoff_initial.count()) *
                                             std::pow(2.0, std::min(failures, 20) - 1));
    std::uniform_real_distribution<double> jitter(0.5, 1.0);
    if (!Sleep(milliseconds(static_cast<int64_t>(base * jitter(rng))))) break;
  }
  SetConnected(false);
}

CameraIngest::CameraIngest(std::shared_ptr<const Building> building, size_t camera,
                           IngestOptions options, LocateOptions locate,
                           std::vector<LocateMethod> methods)
    : state_(std::make_shared<State>(std::move(building), camera, options, std::move(locate),
                                     std::move(methods))) {}

CameraIngest::~CameraIngest() { Stop(Clock::now() + std::chrono::milliseconds(1500)); }

size_t CameraIngest::camera() const { return state_->camera; }

void CameraIngest::Start() {
  if (worker_.joinable()) return;
  state_->stop = false;
  worker_ = std::thread([state = state_] {
    state->Run();
    {
      const std::lock_guard lock(state->stop_mutex);
      state->done = true;
    }
    state->stop_cv.notify_all();
  });
}

void CameraIngest::RequestStop() {
  {
    const std::lock_guard lock(state_->stop_mutex);
    state_->stop = true;
  }
  state_->stop_cv.notify_all();
}

void CameraIngest::Stop(Clock::time_point deadline) {
  RequestStop();
  if (!worker_.joinable()) return;
  bool done = false;
  {
    std::unique_lock lock(state_->stop_mutex);
    done = state_->stop_cv.wait_until(lock, deadline, [this] { return state_->done; });
  }
  if (done) {
    worker_.join();
  } else {
    Log(LogLevel::kWarn, "camera reader still blocked; left to end on its own",
        {{"camera", state_->status.id}});
    worker_.detach();
  }
}

CameraStatus CameraIngest::Status() const {
  const State& st = *state_;
  const std::lock_guard lock(st.mutex);
  CameraStatus s = st.status;
  const auto now = Clock::now();
  if (st.status.frames > 0) s.last_frame_age_s = Seconds(now - st.frame_time);
  // The rate of the frames kept over the last 5 s.
  const auto since = now - std::chrono::seconds(5);
  const auto first =
      std::find_if(st.recent.begin(), st.recent.end(), [&](auto t) { return t >= since; });
  const auto n = std::distance(first, st.recent.end());
  s.fps = n >= 2 ? static_cast<double>(n - 1) / Seconds(st.recent.back() - *first) : 0.0;
  if (!st.connected) {
    s.health = st.open_timed_out ? CameraHealth::kStalled : CameraHealth::kOffline;
  } else {
    const auto last =
        st.status.frames > 0 ? std::max(st.frame_time, st.connected_at) : st.connected_at;
    s.health = now - last > st.options.stall_after ? CameraHealth::kStalled : CameraHealth::kOnline;
  }
  return s;
}

std::shared_ptr<const CameraFrameFeatures> CameraIngest::Prepared() {
  State& st = *state_;
  const auto now = Clock::now();
  st.demand_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
  {
    const std::lock_guard lock(st.mutex);
    if (st.frame.empty() || now - st.frame_time > st.options.stall_after) return nullptr;
  }
  const std::lock_guard lock(st.prepare_mutex);
  // The worker keeps it fresh while there is demand; here only the first time, or after a
  // pause in demand left it old.
  if (!st.prepared || now - st.prepared_frame_time > st.options.stall_after) st.PrepareLatest();
  return st.prepared;
}

cv::Mat CameraIngest::LatestFrame() const {
  const std::lock_guard lock(state_->mutex);
  return state_->frame;
}

CameraSet::CameraSet(std::shared_ptr<const Building> building, const IngestOptions& options,
                     const LocateOptions& locate, const std::vector<LocateMethod>& methods)
    : building_(std::move(building)) {
  for (size_t c = 0; c < building_->cameras().size(); ++c) {
    ingests_.push_back(std::make_unique<CameraIngest>(building_, c, options, locate, methods));
  }
}

void CameraSet::Start() {
  for (auto& i : ingests_) i->Start();
}

void CameraSet::RequestStop() {
  for (auto& i : ingests_) i->RequestStop();
}

void CameraSet::Stop(milliseconds wait) {
  RequestStop();  // all at once: each may be in a blocking read
  const auto deadline = Clock::now() + wait;
  for (auto& i : ingests_) i->Stop(deadline);
}

std::vector<CameraStatus> CameraSet::Status() const {
  std::vector<CameraStatus> out;
  for (const auto& i : ingests_) out.push_back(i->Status());
  return out;
}

std::vector<std::shared_ptr<const CameraFrameFeatures>> CameraSet::Prepared() {
  std::vector<std::shared_ptr<const CameraFrameFeatures>> out;
  for (auto& i : ingests_) {
    if (auto p = i->Prepared()) out.push_back(std::move(p));
  }
  return out;
}

std::string CameraSet::Thumbnail(size_t camera, int max_width) const {
  if (camera >= ingests_.size()) return {};
  cv::Mat frame = ingests_[camera]->LatestFrame();
  if (frame.empty()) return {};
  if (frame.cols > max_width) {
    cv::resize(frame, frame, {}, max_width / static_cast<double>(frame.cols),
               max_width / static_cast<double>(frame.cols), cv::INTER_AREA);
  }
  std::vector<uchar> jpeg;
  if (!cv::imencode(".jpg", frame, jpeg, {cv::IMWRITE_JPEG_QUALITY, 80})) return {};
  return std::string(jpeg.begin(), jpeg.end());
}

}  // namespace camnav::server
