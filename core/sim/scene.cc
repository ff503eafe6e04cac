#include "core/sim/scene.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

namespace camnav::sim {
namespace {

// sRGB-ish decoding so that shading and blur happen in linear light.
cv::Mat ToLinear(const cv::Mat& bgr8) {
  cv::Mat colour;
  if (bgr8.channels() == 1) {
    cv::cvtColor(bgr8, colour, cv::COLOR_GRAY2BGR);
  } else if (bgr8.channels() == 4) {
    cv::cvtColor(bgr8, colour, cv::COLOR_BGRA2BGR);
  } else {
    colour = bgr8;
  }
  cv::Mat f;
  colour.convertTo(f, CV_32FC3, 1.0 / 255.0);
  cv::pow(f, 2.2, f);
  return f;
}

}  // namespace

Texture::Texture(const cv::Mat& bgr, const cv::Mat& alpha) {
  levels_.push_back(ToLinear(bgr));
  while (levels_.back().cols > 1 || levels_.back().rows > 1) {
    cv::Mat next;
    const cv::Mat& last = levels_.back();
    cv::resize(last, next, cv::Size(std::max(1, last.cols / 2), std::max(1, last.rows / 2)), 0, 0,
               cv::INTER_AREA);
    levels_.push_back(next);
  }
  if (!alpha.empty()) alpha_ = alpha.clone();
}

Eigen::Vector3f Texture::SampleLevel(size_t level, double s, double t, bool wrap) const {
  const cv::Mat& img = levels_[level];
  const int w = img.cols;
  const int h = img.rows;
  // Texel centres are at integer + 0.5 in texel units.
  double x = s * static_cast<double>(w) / levels_[0].cols - 0.5;
  double y = t * static_cast<double>(h) / levels_[0].rows - 0.5;
  int x0, x1, y0, y1;
  float fx, fy;
  if (wrap) {
    x -= w * std::floor(x / w);
    y -= h * std::floor(y / h);
    x0 = std::min(static_cast<int>(x), w - 1);
    y0 = std::min(static_cast<int>(y), h - 1);
    fx = static_cast<float>(x - x0);
    fy = static_cast<float>(y - y0);
    x1 = x0 + 1 == w ? 0 : x0 + 1;
    y1 = y0 + 1 == h ? 0 : y0 + 1;
  } else {
    x = std::clamp(x, 0.0, static_cast<double>(w - 1));
    y = std::clamp(y, 0.0, static_cast<double>(h - 1));
    x0 = static_cast<int>(x);
    y0 = static_cast<int>(y);
    fx = static_cast<float>(x - x0);
    fy = static_cast<float>(y - y0);
    x1 = std::min(x0 + 1, w - 1);
    y1 = std::min(y0 + 1, h - 1);
  }
  const auto* r0 = img.ptr<cv::Vec3f>(y0);
  const auto* r1 = img.ptr<cv::Vec3f>(y1);
  const cv::Vec3f v =
      (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
  return {v[0], v[1], v[2]};
}

Eigen::Vector3f Texture::Sample(double s, double t, double footprint, bool wrap) const {
  const double lod = footprint > 1.0 ? std::log2(footprint) : 0.0;
  const double max_level = static_cast<double>(levels_.size() - 1);
  const double l = std::min(lod, max_level);
  const size_t l0 = static_cast<size_t>(std::floor(l));
  const float frac = static_cast<float>(l - static_cast<double>(l0));
  const Eigen::Vector3f a = SampleLevel(l0, s, t, wrap);
  if (frac <= 0.0f || l0 + 1 >= levels_.size()) return a;
  return (1 - frac) * a + frac * SampleLevel(l0 + 1, s, t, wrap);
}

float Texture::Alpha(double s, double t) const {
  if (alpha_.empty()) return 1.0f;
  const cv::Mat& a = alpha_;
  const int x = std::clamp(static_cast<int>(s), 0, a.cols - 1);
  const int y = std::clamp(static_cast<int>(t), 0, a.rows - 1);
  return a.at<uint8_t>(y, x) / 255.0f;
}

Surface FacingRectangle(const Eigen::Vector3d& center, const Eigen::Vector3d& normal,
                        const Eigen::Vector3d& up, double width_m, double height_m) {
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d u = (up - up.dot(n) * n).normalized();
  const Eigen::Vector3d right = u.cross(n);  // seen from in front, texture x runs to the right
  Surface s;
  s.origin = center - 0.5 * width_m * right + 0.5 * height_m * u;
  s.u_edge = width_m * right;
  s.v_edge = -height_m * u;
  return s;
}

}  // namespace camnav::sim
