#include "core/sim/nuisance.h"

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace camnav::sim {

std::optional<std::string> CameraResponse::Check() const {
  if (!(exposure > 0.0) || !std::isfinite(exposure)) return "exposure must be > 0";
  if (!(gamma > 0.0) || !std::isfinite(gamma)) return "gamma must be > 0";
  if (!(noise_sigma >= 0.0) || noise_sigma > 64.0) return "noise_sigma must be in [0, 64]";
  if (!(motion_blur_px >= 0.0) || motion_blur_px > 100.0) {
    return "motion_blur_px must be in [0, 100]";
  }
  if (!std::isfinite(motion_blur_angle_deg)) return "motion_blur_angle_deg must be finite";
  return std::nullopt;
}

cv::Mat Develop(const cv::Mat& linear, const CameraResponse& r, uint64_t seed) {
  cv::Mat img = linear * r.exposure;
  if (r.motion_blur_px >= 1.0) {
    const int size = static_cast<int>(std::ceil(r.motion_blur_px)) | 1;
    cv::Mat kernel = cv::Mat::zeros(size, size, CV_32F);
    const double a = r.motion_blur_angle_deg * CV_PI / 180.0;
    const cv::Point2d c(size / 2.0, size / 2.0);
    const cv::Point2d d(0.5 * r.motion_blur_px * std::cos(a), 0.5 * r.motion_blur_px * std::sin(a));
    cv::line(kernel, c - d, c + d, cv::Scalar(1.0), 1, cv::LINE_AA);
    const double total = cv::sum(kernel)[0];
    if (total > 0) kernel /= total;
    cv::filter2D(img, img, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  }
  // Tone curve: linear -> display, with the extra gamma.
  cv::max(img, 0.0, img);
  cv::min(img, 1.0, img);
  cv::pow(img, 1.0 / (2.2 * r.gamma), img);
  if (r.noise_sigma > 0.0) {
    // Shot noise grows with the signal, read noise does not: sigma(v) = s * (0.3 + 0.7 sqrt(2v)).
    cv::Mat noise(img.size(), CV_32FC3);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::Mat scale;
    cv::sqrt(img * 2.0, scale);
    scale = scale * 0.7 + 0.3;
    img += noise.mul(scale) * (r.noise_sigma / 255.0);
  }
  cv::Mat out;
  img.convertTo(out, CV_8UC3, 255.0);
  return out;
}

}  // namespace camnav::sim
