// Opening a camera's `source` (building-format.md: file:, rtsp://, rtsps://, v4l2:) and other
// videos through OpenCV's video I/O, the same way in `camnav` and camnavd.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <opencv2/core/mat.hpp>

namespace cv {
class VideoCapture;
}

namespace camnav::media {

struct SourceOptions {
  // For network streams (FFmpeg): how long opening and each read may block.
  std::chrono::milliseconds open_timeout{5000};
  std::chrono::milliseconds read_timeout{5000};
};

// Sets FFmpeg's options for network streams, unless the environment already gives them
// (OPENCV_FFMPEG_CAPTURE_OPTIONS): RTSP over TCP (large frames are not lost as UDP datagrams)
// and a 500 KB probe with no frames read to guess the rate (the camera's `fps` paces the
// ingest), so that opening takes a fraction of a second rather than seconds: a 2 fps stream's
// rate guess alone took 1.5 s. Call once at start, before any thread opens a source.
void SetStreamDefaults();

// A file: source naming one still image (no printf-style % pattern, an image extension).
bool IsStillImage(const std::string& source);

// Opens `source` into `capture`; the reason when it cannot be opened. A still image cannot be
// opened as a video (read it with ReadStill).
std::optional<std::string> OpenSource(const std::string& source, cv::VideoCapture& capture,
                                      const SourceOptions& options = {});

// A video file or a printf-style image sequence ("frames/%05d.png"), as the commands take them.
std::optional<std::string> OpenVideo(const std::string& path, cv::VideoCapture& capture);

// The image of a still file: source (BGR), empty when it cannot be read.
cv::Mat ReadStill(const std::string& source);

// The first frame of a source (or its still image), as a one-shot job reads it; empty when
// there is none.
cv::Mat FirstFrame(const std::string& source, const SourceOptions& options = {});

// The rate a video declares, or `fallback` when it declares none (image sequences).
double VideoFps(cv::VideoCapture& capture, double fallback);

// The width and height a JPEG's frame header declares; empty when `bytes` is not a JPEG.
std::optional<std::pair<int, int>> JpegSize(std::string_view bytes);

// JPEG bytes to a BGR image; the reason when they are not one or do not decode. A JPEG
// declaring more than max_pixels is refused before anything is allocated for it.
std::optional<std::string> DecodeJpeg(std::string_view bytes, cv::Mat& image,
                                      int64_t max_pixels = int64_t{4096} * 4096);

}  // namespace camnav::media
