#include "media/camera_source.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

namespace camnav::media {
namespace {

bool StartsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

}  // namespace

void SetStreamDefaults() {
  ::setenv("OPENCV_FFMPEG_CAPTURE_OPTIONS", "rtsp_transport;tcp|probesize;500000|fpsprobesize;0",
           0);
}

bool IsStillImage(const std::string& source) {
  if (!StartsWith(source, "file:") || source.find('%') != std::string::npos) return false;
  const std::string path = Lower(source);
  for (const char* ext : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"}) {
    const std::string e(ext);
    if (path.size() > e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0) {
      return true;
    }
  }
  return false;
}

std::optional<std::string> OpenSource(const std::string& source, cv::VideoCapture& capture,
                                      const SourceOptions& options) {
  if (IsStillImage(source)) return "a still image is not a video";
  bool opened = false;
  try {
    if (StartsWith(source, "file:")) {
      return OpenVideo(source.substr(5), capture);
    }
    if (StartsWith(source, "v4l2:")) {
      const std::string device = source.substr(5);
      opened = capture.open(device, cv::CAP_V4L2);
    } else if (StartsWith(source, "rtsp://") || StartsWith(source, "rtsps://")) {
      const std::vector<int> params = {
          cv::CAP_PROP_OPEN_TIMEOUT_MSEC, static_cast<int>(options.open_timeout.count()),
          cv::CAP_PROP_READ_TIMEOUT_MSEC, static_cast<int>(options.read_timeout.count())};
      opened = capture.open(source, cv::CAP_FFMPEG, params);
    } else {
      return "unknown kind of source (rtsp://, rtsps://, v4l2: or file:)";
    }
  } catch (const cv::Exception& e) {
    return std::string("OpenCV: ") + e.what();
  }
  if (!opened) return "cannot open the stream";
  return std::nullopt;
}

std::optional<std::string> OpenVideo(const std::string& path, cv::VideoCapture& capture) {
  bool opened = false;
  try {
    opened = path.find('%') != std::string::npos ? capture.open(path, cv::CAP_IMAGES)
                                                 : capture.open(path, cv::CAP_FFMPEG);
  } catch (const cv::Exception& e) {
    return std::string("OpenCV: ") + e.what();
  }
  if (!opened) return "cannot open " + path;
  return std::nullopt;
}

cv::Mat ReadStill(const std::string& source) {
  if (!StartsWith(source, "file:")) return {};
  return cv::imread(source.substr(5), cv::IMREAD_COLOR);
}

cv::Mat FirstFrame(const std::string& source, const SourceOptions& options) {
  if (IsStillImage(source)) return ReadStill(source);
  cv::VideoCapture capture;
  cv::Mat frame;
  if (!OpenSource(source, capture, options)) capture.read(frame);
  return frame;
}

double VideoFps(cv::VideoCapture& capture, double fallback) {
  if (capture.getBackendName() == "CV_IMAGES") return fallback;
  const double fps = capture.get(cv::CAP_PROP_FPS);
  return std::isfinite(fps) && fps > 0.1 && fps < 1000 ? fps : fallback;
}

std::optional<std::pair<int, int>> JpegSize(std::string_view bytes) {
  const auto byte = [&](size_t i) { return static_cast<unsigned char>(bytes[i]); };
  if (bytes.size() < 4 || byte(0) != 0xFF || byte(1) != 0xD8) return std::nullopt;
  size_t i = 2;
  while (i + 4 <= bytes.size()) {
    if (byte(i) != 0xFF) return std::nullopt;
    const unsigned marker = byte(i + 1);
    if (marker == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {
      i += 2;  // markers without a length
      continue;
    }
    const size_t length = (size_t{byte(i + 2)} << 8) | byte(i + 3);
    if (length < 2) return std::nullopt;
    const bool frame_header =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (frame_header) {
      if (length < 7 || i + 9 > bytes.size()) return std::nullopt;
      const int height = (byte(i + 5) << 8) | byte(i + 6);
      const int width = (byte(i + 7) << 8) | byte(i + 8);
      if (width == 0 || height == 0) return std::nullopt;
      return std::make_pair(width, height);
    }
    if (marker == 0xDA || marker == 0xD9) return std::nullopt;  // scan data before any frame
    i += 2 + length;
  }
  return std::nullopt;
}

std::optional<std::string> DecodeJpeg(std::string_view bytes, cv::Mat& image, int64_t max_pixels) {
  const auto size = JpegSize(bytes);
  if (!size) return "not a JPEG (no frame header)";
  if (int64_t{size->first} * size->second > max_pixels) {
    return "the JPEG is " + std::to_string(size->first) + "x" + std::to_string(size->second) +
           ", more than " + std::to_string(max_pixels) + " pixels";
  }
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1,
                    const_cast<char*>(bytes.data()));  // only read: imdecode copies out
  try {
    image = cv::imdecode(raw, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    image.release();
    return std::string("the JPEG does not decode: ") + e.what();
  }
  if (image.empty()) return "the JPEG does not decode";
  return std::nullopt;
}

}  // namespace camnav::media
