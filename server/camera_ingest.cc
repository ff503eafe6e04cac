#include "server/camera_ingest.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <nlohmann/json.hpp>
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
  if (backoff_initial.count() <= 0 || backoff_max < backoff_initial) {
    return "backoff_initial must be > 0 and <= backoff_max";
  }
  if (stall_after.count() <= 0) return "stall_after must be > 0";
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

CameraIngest::CameraIngest(std::shared_ptr<const Building> building, size_t camera,
                           IngestOptions options, LocateOptions locate,
                           std::vector<LocateMethod> methods)
    : building_(std::move(building)),
      camera_(camera),
      options_(options),
      locate_(std::move(locate)),
      methods_(std::move(methods)) {
  status_.id = building_->cameras()[camera_].id;
}

CameraIngest::~CameraIngest() { Stop(); }

void CameraIngest::Start() {
  if (worker_.joinable()) return;
  stop_ = false;
  worker_ = std::thread([this] { Run(); });
}

void CameraIngest::RequestStop() {
  {
    const std::lock_guard lock(stop_mutex_);
    stop_ = true;
  }
  stop_cv_.notify_all();
}

void CameraIngest::Stop() {
  RequestStop();
  if (worker_.joinable()) worker_.join();
}

bool CameraIngest::Sleep(milliseconds duration) {
  std::unique_lock lock(stop_mutex_);
  return !stop_cv_.wait_for(lock, duration, [this] { return stop_.load(); });
}

void CameraIngest::Run() {
  const Camera& cam = building_->cameras()[camera_];
  const bool is_file = cam.source.rfind("file:", 0) == 0;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / std::max(0.01, cam.fps)));
  std::mt19937_64 rng(std::random_device{}());
  int failures = 0;  // consecutive connections that gave no frame
  bool first = true;
  media::SourceOptions source_options;
  source_options.open_timeout = options_.open_timeout;
  source_options.read_timeout = options_.read_timeout;

  while (!stop_) {
    if (!first) {
      const std::lock_guard lock(mutex_);
      ++status_.reconnects;
    }
    first = false;
    int64_t kept = 0;
    if (media::IsStillImage(cam.source)) {
      // One image stands for the camera: kept fresh at the camera's rate, read once.
      cv::Mat still = media::ReadStill(cam.source);
      if (!still.empty()) {
        {
          const std::lock_guard lock(mutex_);
          connected_ = true;
          connected_at_ = Clock::now();
        }
        for (bool same = false; !stop_; same = true) {
          Keep(still, same);
          if (!Sleep(std::chrono::duration_cast<milliseconds>(period))) break;
        }
        break;
      }
      const std::lock_guard lock(mutex_);
      status_.last_error = "cannot read the image";
    } else {
      cv::VideoCapture capture;
      const auto error = media::OpenSource(cam.source, capture, source_options);
      if (error) {
        const std::lock_guard lock(mutex_);
        status_.last_error = *error;
        connected_ = false;
      } else {
        {
          const std::lock_guard lock(mutex_);
          connected_ = true;
          connected_at_ = Clock::now();
        }
        Log(LogLevel::kInfo, "camera connected",
            {{"camera", cam.id}, {"source", cam.source_redacted}});
        auto next_keep = Clock::now();
        cv::Mat image;
        while (!stop_) {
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
              }
            }
          } catch (const cv::Exception& e) {
            const std::lock_guard lock(mutex_);
            status_.last_error = "OpenCV: " + std::string(e.what());
            ok = false;
          }
          if (!ok) {
            if (is_file && options_.loop_files && kept > 0) break;  // the end: start again
            const std::lock_guard lock(mutex_);
            ++status_.read_errors;
            if (status_.last_error.empty()) status_.last_error = "the stream ended or timed out";
            break;
          }
        }
        {
          const std::lock_guard lock(mutex_);
          connected_ = false;
        }
        if (!stop_ && !(is_file && kept > 0)) {
          Log(LogLevel::kWarn, "camera disconnected",
              {{"camera", cam.id}, {"source", cam.source_redacted}});
        }
      }
    }
    if (stop_) break;
    if (is_file && kept > 0 && options_.loop_files) {
      failures = 0;
      continue;  // a file that played: play it again at once
    }
    failures = kept > 0 ? 0 : failures + 1;
    // Jittered exponential backoff, capped, forever.
    const double base = std::min<double>(static_cast<double>(options_.backoff_max.count()),
                                         static_cast<double>(options_.backoff_initial.count()) *
                                             std::pow(2.0, std::min(failures, 20) - 1));
    std::uniform_real_distribution<double> jitter(0.5, 1.0);
    if (!Sleep(milliseconds(static_cast<int64_t>(base * jitter(rng))))) break;
  }
  const std::lock_guard lock(mutex_);
  connected_ = false;
}

bool CameraIngest::Keep(const cv::Mat& image, bool same_as_before) {
  const Intrinsics& k = building_->cameras()[camera_].intrinsics;
  const std::lock_guard lock(mutex_);
  if (image.cols != k.width || image.rows != k.height) {
    ++status_.read_errors;
    status_.last_error = "frames are " + std::to_string(image.cols) + "x" +
                         std::to_string(image.rows) + ", the camera's intrinsics say " +
                         std::to_string(k.width) + "x" + std::to_string(k.height);
    return false;
  }
  if (!same_as_before) {
    frame_ = image;
    ++frame_seq_;
  }
  frame_time_ = Clock::now();
  ++status_.frames;
  status_.last_error.clear();
  recent_.push_back(frame_time_);
  const auto since = frame_time_ - std::chrono::seconds(5);
  while (!recent_.empty() && recent_.front() < since) recent_.pop_front();
  return true;
}

CameraStatus CameraIngest::Status() const {
  const std::lock_guard lock(mutex_);
  CameraStatus s = status_;
  const auto now = Clock::now();
  if (status_.frames > 0) s.last_frame_age_s = Seconds(now - frame_time_);
  // Frames kept over the last 5 s.
  const auto since = now - std::chrono::seconds(5);
  const auto n = std::count_if(recent_.begin(), recent_.end(), [&](auto t) { return t >= since; });
  s.fps = static_cast<double>(n) / 5.0;
  if (!connected_) {
    s.health = CameraHealth::kOffline;
  } else {
    const auto last = status_.frames > 0 ? std::max(frame_time_, connected_at_) : connected_at_;
    s.health = now - last > options_.stall_after ? CameraHealth::kStalled : CameraHealth::kOnline;
  }
  return s;
}

std::shared_ptr<const CameraFrameFeatures> CameraIngest::Prepared() {
  cv::Mat frame;
  int64_t seq = 0;
  {
    const std::lock_guard lock(mutex_);
    if (frame_.empty() || Clock::now() - frame_time_ > options_.stall_after) return nullptr;
    frame = frame_;
    seq = frame_seq_;
  }
  const std::lock_guard lock(prepare_mutex_);
  if (prepared_seq_ != seq) {
    prepared_ = std::make_shared<const CameraFrameFeatures>(
        PrepareCameraFrame(*building_, camera_, frame, locate_, methods_));
    prepared_seq_ = seq;
  }
  return prepared_;
}

cv::Mat CameraIngest::LatestFrame() const {
  const std::lock_guard lock(mutex_);
  return frame_;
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

void CameraSet::Stop() {
  for (auto& i : ingests_) i->RequestStop();  // all at once: each may be in a blocking read
  for (auto& i : ingests_) i->Stop();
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

}  // namespace camnav::server
