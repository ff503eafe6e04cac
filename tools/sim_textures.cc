#include "tools/sim_textures.h"

#include <algorithm>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace camnav::tools {
namespace {

// Smooth random noise in [0, 1], CV_32F, `size` x `size`, features about size / cells wide.
cv::Mat SmoothNoise(int size, int cells, uint64_t seed) {
  cv::Mat small(cells, cells, CV_32F);
  cv::RNG rng(seed);
  rng.fill(small, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::Mat big;
  cv::resize(small, big, cv::Size(size, size), 0, 0, cv::INTER_CUBIC);
  return big;
}

cv::Mat GreyDetail(const cv::Mat& photo, int size, uint64_t seed) {
  cv::Mat grey;
  if (photo.empty()) {
    grey = 0.6 * SmoothNoise(size, 24, seed) + 0.4 * SmoothNoise(size, 96, seed + 1);
  } else {
    cv::Mat g = photo;
    if (photo.channels() == 3) cv::cvtColor(photo, g, cv::COLOR_BGR2GRAY);
    cv::resize(g, g, cv::Size(size, size), 0, 0, cv::INTER_AREA);
    g.convertTo(grey, CV_32F, 1.0 / 255.0);
  }
  cv::Scalar mean, stddev;
  cv::meanStdDev(grey, mean, stddev);
  return (grey - mean[0]) / std::max(1e-3, stddev[0]);
}

}  // namespace

cv::Mat WallTexture(const cv::Mat& photo, uint64_t seed) {
  const int size = 512;
  const cv::Mat detail = GreyDetail(photo, size, seed);
  cv::Mat out(size, size, CV_8UC3);
  cv::RNG rng(seed + 7);
  const cv::Vec3f base(static_cast<float>(rng.uniform(205, 235)),
                       static_cast<float>(rng.uniform(210, 235)),
                       static_cast<float>(rng.uniform(210, 238)));
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const float d = 5.0f * detail.at<float>(y, x);
      const cv::Vec3f v = base + cv::Vec3f(d, d, d);
      out.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<uint8_t>(v[0]), cv::saturate_cast<uint8_t>(v[1]),
                    cv::saturate_cast<uint8_t>(v[2]));
    }
  }
  return out;
}

cv::Mat FloorTexture(const cv::Mat& photo, uint64_t seed) {
  const int size = 512;
  const int tiles = 4;
  const int tile = size / tiles;
  const cv::Mat detail = GreyDetail(photo, size, seed);
  cv::RNG rng(seed + 11);
  cv::Mat out(size, size, CV_8UC3);
  for (int ty = 0; ty < tiles; ++ty) {
    for (int tx = 0; tx < tiles; ++tx) {
      const float shade = static_cast<float>(rng.uniform(150, 185));
      for (int y = ty * tile; y < (ty + 1) * tile; ++y) {
        for (int x = tx * tile; x < (tx + 1) * tile; ++x) {
          const bool grout = (x % tile) < 3 || (y % tile) < 3;
          const float v = grout ? 95.0f : shade + 8.0f * detail.at<float>(y, x);
          out.at<cv::Vec3b>(y, x) =
              cv::Vec3b(cv::saturate_cast<uint8_t>(v * 0.96f), cv::saturate_cast<uint8_t>(v),
                        cv::saturate_cast<uint8_t>(v * 1.04f));
        }
      }
    }
  }
  return out;
}

cv::Mat CeilingTexture() {
  const int size = 256;
  cv::Mat out(size, size, CV_8UC3, cv::Scalar(238, 240, 240));
  for (int k = 0; k <= 2; ++k) {
    const int p = std::min(size - 2, k * size / 2);
    cv::rectangle(out, cv::Rect(p, 0, 3, size), cv::Scalar(175, 175, 175), cv::FILLED);
    cv::rectangle(out, cv::Rect(0, p, size, 3), cv::Scalar(175, 175, 175), cv::FILLED);
  }
  return out;
}

cv::Mat SignTexture(const std::string& text, const cv::Mat& logo, double width_m, double height_m,
                    uint64_t seed) {
  const double px_per_m = std::clamp(700.0 / std::max(width_m, height_m), 150.0, 600.0);
  const int w = std::max(32, static_cast<int>(width_m * px_per_m));
  const int h = std::max(16, static_cast<int>(height_m * px_per_m));
  cv::RNG rng(seed);
  const cv::Scalar plate(rng.uniform(20, 120), rng.uniform(40, 140), rng.uniform(60, 200));
  cv::Mat out(h, w, CV_8UC3, plate);
  const int border = std::max(2, h / 20);
  cv::rectangle(out, cv::Rect(0, 0, w, h), cv::Scalar(245, 245, 245), border);
  int text_left = 2 * border;
  if (!logo.empty()) {
    const int side = h - 4 * border;
    const int logo_w = std::min(w / 2, side * logo.cols / std::max(1, logo.rows));
    cv::Mat resized;
    cv::resize(logo, resized, cv::Size(std::max(1, logo_w), std::max(1, side)), 0, 0,
               cv::INTER_AREA);
    if (resized.channels() == 1) cv::cvtColor(resized, resized, cv::COLOR_GRAY2BGR);
    resized.copyTo(out(cv::Rect(2 * border, 2 * border, resized.cols, resized.rows)));
    text_left += resized.cols + 2 * border;
  }
  // Fit the text in what is left, on one line.
  const int font = cv::FONT_HERSHEY_DUPLEX;
  const int room_w = w - text_left - 2 * border;
  if (room_w > 8 && !text.empty()) {
    int baseline = 0;
    const cv::Size unit = cv::getTextSize(text, font, 1.0, 2, &baseline);
    const double scale = std::min(0.6 * h / std::max(1, unit.height),
                                  static_cast<double>(room_w) / std::max(1, unit.width));
    const int thickness = std::max(1, static_cast<int>(scale * 2));
    const cv::Size size = cv::getTextSize(text, font, scale, thickness, &baseline);
    cv::putText(out, text, cv::Point(text_left, (h + size.height) / 2), font, scale,
                cv::Scalar(250, 250, 250), thickness, cv::LINE_AA);
  }
  return out;
}

cv::Mat ClothesTexture(const cv::Mat& photo, int width, int height, uint64_t seed) {
  cv::RNG rng(seed);
  if (photo.empty()) {
    return cv::Mat(height, width, CV_8UC3,
                   cv::Scalar(rng.uniform(20, 200), rng.uniform(20, 200), rng.uniform(20, 200)));
  }
  const int cw = std::max(1, std::min(photo.cols, photo.cols / 3 + 1));
  const int ch = std::max(1, std::min(photo.rows, cw * height / std::max(1, width)));
  const int x = rng.uniform(0, std::max(1, photo.cols - cw));
  const int y = rng.uniform(0, std::max(1, photo.rows - ch));
  cv::Mat out;
  cv::resize(photo(cv::Rect(x, y, cw, ch)), out, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  if (out.channels() == 1) cv::cvtColor(out, out, cv::COLOR_GRAY2BGR);
  return out;
}

}  // namespace camnav::tools
