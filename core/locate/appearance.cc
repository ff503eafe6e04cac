#include "core/locate/appearance.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace camnav {
namespace {

// The region's bounding box in the phone frame with `margin` around it, clipped to the frame.
std::optional<cv::Rect> PhoneBox(const cv::Mat& phone_from_camera,
                                 const std::vector<cv::Point2f>& region_in_camera,
                                 const cv::Mat& phone, int margin,
                                 std::vector<cv::Point2f>& in_phone) {
  cv::perspectiveTransform(region_in_camera, in_phone, phone_from_camera);
  for (const auto& q : in_phone) {
    if (!(std::abs(q.x) < 1e6f && std::abs(q.y) < 1e6f)) return std::nullopt;
  }
  const cv::Rect box =
      (cv::boundingRect(in_phone) + cv::Size(2 * margin, 2 * margin) - cv::Point(margin, margin)) &
      cv::Rect(0, 0, phone.cols, phone.rows);
  if (box.area() < 200) return std::nullopt;
  return box;
}

cv::Mat Shift(const cv::Rect& box) {
  return (cv::Mat_<double>(3, 3) << 1, 0, -box.x, 0, 1, -box.y, 0, 0, 1);
}

// The camera frame warped into `box` of the phone frame, and where it covers the region.
void WarpIntoBox(const cv::Mat& camera, const cv::Mat& phone_from_camera, const cv::Rect& box,
                 const std::vector<cv::Point2f>& in_phone, cv::Mat& warped, cv::Mat& mask) {
  const cv::Mat box_from_camera = Shift(box) * phone_from_camera;
  cv::warpPerspective(camera, warped, box_from_camera, box.size(), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat covered;
  cv::warpPerspective(cv::Mat(camera.size(), CV_8UC1, cv::Scalar(255)), covered, box_from_camera,
                      box.size(), cv::INTER_NEAREST);
  mask = cv::Mat::zeros(box.size(), CV_8UC1);
  std::vector<cv::Point> polygon;
  for (const auto& q : in_phone) polygon.emplace_back(cvRound(q.x) - box.x, cvRound(q.y) - box.y);
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{polygon}, cv::Scalar(255));
  mask &= covered;
}

// Gauss-Newton alignment of `input` to `templ` (grey, 8-bit, the same size) under a homography,
// inverse compositional (Baker and Matthews, "Lucas-Kanade 20 years on"): the template's
// Jacobian and Hessian are computed once, so a step costs one warp and eight dot products. Both
// images are normalised to zero mean and unit deviation over `mask` at every step, so that
// brightness and contrast do not count, as in the correlation coefficient ECC maximises.
// `input_from_template` (3x3, CV_64F, template pixels to input pixels) is the start and the
// result. False when either image is flat over the mask or a step is degenerate.
bool AlignInverseCompositional(const cv::Mat& templ, const cv::Mat& input, const cv::Mat& mask,
                               int iterations, cv::Mat& input_from_template) {
  cv::Mat t, in;
  templ.convertTo(t, CV_32F);
  input.convertTo(in, CV_32F);
  cv::GaussianBlur(t, t, cv::Size(3, 3), 0);
  cv::GaussianBlur(in, in, cv::Size(3, 3), 0);
  cv::Scalar mean, deviation;
  cv::meanStdDev(t, mean, deviation, mask);
  if (!(deviation[0] > 1e-3)) return false;
  t = (t - mean[0]) / deviation[0];
  cv::Mat gx, gy;
  cv::Sobel(t, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(t, gy, CV_32F, 0, 1, 3, 1.0 / 8);
  // Normalised coordinates u = (x - cx) / s keep the Hessian well conditioned.
  const double cx = (t.cols - 1) / 2.0, cy = (t.rows - 1) / 2.0;
  const double s = std::max(t.cols, t.rows) / 2.0;
  const cv::Mat normal_from_pixel =
      (cv::Mat_<double>(3, 3) << 1 / s, 0, -cx / s, 0, 1 / s, -cy / s, 0, 0, 1);
  const cv::Mat pixel_from_normal = normal_from_pixel.inv();
  // The steepest descent images, zero outside the mask: the template's gradient times the
  // homography's derivative at the identity.
  std::array<cv::Mat, 8> steepest;
  for (auto& image : steepest) image = cv::Mat::zeros(t.size(), CV_32F);
  for (int y = 0; y < t.rows; ++y) {
    const uchar* m = mask.ptr<uchar>(y);
    const float* px = gx.ptr<float>(y);
    const float* py = gy.ptr<float>(y);
    std::array<float*, 8> out;
    for (size_t i = 0; i < 8; ++i) out[i] = steepest[i].ptr<float>(y);
    const float v = static_cast<float>((y - cy) / s);
    for (int x = 0; x < t.cols; ++x) {
      if (!m[x]) continue;
      const float u = static_cast<float>((x - cx) / s);
      const float gu = px[x] * static_cast<float>(s), gv = py[x] * static_cast<float>(s);
      const float radial = gu * u + gv * v;
      out[0][x] = gu * u;
      out[1][x] = gu * v;
      out[2][x] = gu;
      out[3][x] = gv * u;
      out[4][x] = gv * v;
      out[5][x] = gv;
      out[6][x] = -u * radial;
      out[7][x] = -v * radial;
    }
  }
  Eigen::Matrix<double, 8, 8> hessian;
  Eigen::Matrix<double, 8, 1> sum, with_template;
  for (Eigen::Index i = 0; i < 8; ++i) {
    const cv::Mat& a = steepest[static_cast<size_t>(i)];
    for (Eigen::Index j = i; j < 8; ++j) {
      hessian(i, j) = hessian(j, i) = a.dot(steepest[static_cast<size_t>(j)]);
    }
    sum(i) = cv::sum(a)[0];
    with_template(i) = a.dot(t);
  }
  const Eigen::LDLT<Eigen::Matrix<double, 8, 8>> solver(hessian);
  if (solver.info() != Eigen::Success || !solver.isPositive()) return false;
  cv::Mat w = normal_from_pixel * input_from_template * pixel_from_normal;
  cv::Mat warped;
  for (int k = 0; k < iterations; ++k) {
    cv::warpPerspective(in, warped, pixel_from_normal * w * normal_from_pixel, t.size(),
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
    cv::meanStdDev(warped, mean, deviation, mask);
    if (!(deviation[0] > 1e-3)) return false;
    // Sum over the mask of steepest_i * ((warped - mean) / deviation - t).
    Eigen::Matrix<double, 8, 1> b;
    for (Eigen::Index i = 0; i < 8; ++i) {
      b(i) = (steepest[static_cast<size_t>(i)].dot(warped) - mean[0] * sum(i)) / deviation[0] -
             with_template(i);
    }
    const Eigen::Matrix<double, 8, 1> dp = solver.solve(b);
    if (!dp.allFinite()) return false;
    const cv::Mat step = (cv::Mat_<double>(3, 3) << 1 + dp(0), dp(1), dp(2), dp(3), 1 + dp(4),
                          dp(5), dp(6), dp(7), 1);
    if (std::abs(cv::determinant(step)) < 1e-9) return false;
    w = w * step.inv();
    // Stop once the step moves no pixel of the template by more than about a thousandth.
    const double moved =
        s * (dp.segment<2>(0).lpNorm<1>() + std::abs(dp(2)) + dp.segment<2>(3).lpNorm<1>() +
             std::abs(dp(5)) + dp.segment<2>(6).lpNorm<1>());
    if (moved < 1e-3) break;
  }
  input_from_template = pixel_from_normal * w * normal_from_pixel;
  return true;
}
}  // namespace

std::optional<cv::Mat> AlignWarped(const cv::Mat& camera, const cv::Mat& phone_from_camera,
                                   const std::vector<cv::Point2f>& region_in_camera,
                                   const cv::Mat& phone, double max_shift_px, int max_iterations) {
  if (camera.empty() || phone.empty() || region_in_camera.size() < 3) return std::nullopt;
  std::vector<cv::Point2f> in_phone;
  const int margin = static_cast<int>(std::ceil(max_shift_px)) + 4;
  const auto box = PhoneBox(phone_from_camera, region_in_camera, phone, margin, in_phone);
  if (!box) return std::nullopt;
  cv::Mat warped, mask;
  WarpIntoBox(camera, phone_from_camera, *box, in_phone, warped, mask);
  // Align at most kMaxSide pixels across: the cost grows with the area, while a large region
  // pins the pose well enough at a coarser scale.
  constexpr double kMaxSide = 320.0;
  const double scale = std::min(1.0, kMaxSide / std::max(box->width, box->height));
  cv::Mat template_image = warped, input = phone(*box);
  // Both images to the same whole number of pixels; each axis's scale is that size's ratio
  // (rounding makes them differ by up to half a pixel across the region).
  const cv::Size small(std::max(1, cvRound(box->width * scale)),
                       std::max(1, cvRound(box->height * scale)));
  if (scale < 1.0) {
    cv::resize(warped, template_image, small, 0, 0, cv::INTER_AREA);
    cv::resize(phone(*box), input, small, 0, 0, cv::INTER_AREA);
    cv::resize(mask, mask, small, 0, 0, cv::INTER_NEAREST);
  }
  cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
  if (cv::countNonZero(mask) < 400) return std::nullopt;
  cv::Mat w = cv::Mat::eye(3, 3, CV_64F);
  if (!AlignInverseCompositional(template_image, input, mask, max_iterations, w)) {
    return std::nullopt;
  }
  const double sx = static_cast<double>(small.width) / box->width;
  const double sy = static_cast<double>(small.height) / box->height;
  const cv::Mat to_small = (cv::Mat_<double>(3, 3) << sx, 0, 0, 0, sy, 0, 0, 0, 1);
  const cv::Mat refined =
      Shift(*box).inv() * to_small.inv() * w * to_small * Shift(*box) * phone_from_camera;
  std::vector<cv::Point2f> moved;
  cv::perspectiveTransform(region_in_camera, moved, refined);
  for (size_t i = 0; i < moved.size(); ++i) {
    if (cv::norm(moved[i] - in_phone[i]) > max_shift_px) return std::nullopt;
  }
  return refined;
}

double WarpedNcc(const cv::Mat& camera, const cv::Mat& phone_from_camera,
                 const std::vector<cv::Point2f>& region_in_camera, const cv::Mat& phone) {
  if (camera.empty() || phone.empty() || region_in_camera.size() < 3) return -1;
  std::vector<cv::Point2f> in_phone;
  // Room for the blur around the region.
  const auto box = PhoneBox(phone_from_camera, region_in_camera, phone, 8, in_phone);
  if (!box) return -1;
  cv::Mat warped, mask;
  WarpIntoBox(camera, phone_from_camera, *box, in_phone, warped, mask);
  if (cv::countNonZero(mask) < 200) return -1;
  // Blurred, so that the two sampling grids do not count.
  cv::Mat a, c;
  phone(*box).convertTo(a, CV_32F);
  warped.convertTo(c, CV_32F);
  cv::GaussianBlur(a, a, cv::Size(0, 0), 2.0);
  cv::GaussianBlur(c, c, cv::Size(0, 0), 2.0);
  cv::Scalar ma, sa, mc, sc;
  cv::meanStdDev(a, ma, sa, mask);
  cv::meanStdDev(c, mc, sc, mask);
  if (sa[0] < 1e-6 || sc[0] < 1e-6) return -1;
  cv::Mat prod = (a - ma[0]).mul(c - mc[0]);
  const double cov = cv::mean(prod, mask)[0];
  return cov / (sa[0] * sc[0]);
}

}  // namespace camnav
