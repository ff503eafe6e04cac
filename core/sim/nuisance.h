// What a real camera does to the light it gets: exposure, motion blur, sensor noise and its
// tone curve. JPEG compression is applied when frames are encoded (tools/).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core/mat.hpp>

namespace camnav::sim {

struct CameraResponse {
  double exposure = 1.0;               // multiplies linear light
  double gamma = 1.0;                  // extra exponent on the tone curve (> 1 darker mid-tones)
  double noise_sigma = 0.0;            // std. dev. in 8-bit levels at mid grey (shot + read noise)
  double motion_blur_px = 0.0;         // length of a linear blur along the image motion
  double motion_blur_angle_deg = 0.0;  // its direction in the image (0 = along +x)

  std::optional<std::string> Check() const;
};

// Turns a linear CV_32FC3 rendering into an 8-bit BGR frame. Deterministic for a given seed.
cv::Mat Develop(const cv::Mat& linear, const CameraResponse& response, uint64_t seed);

}  // namespace camnav::sim
