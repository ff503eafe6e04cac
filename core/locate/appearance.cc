#include "core/locate/appearance.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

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
  if (scale < 1.0) {
    cv::resize(warped, template_image, cv::Size(), scale, scale, cv::INTER_AREA);
    cv::resize(phone(*box), input, template_image.size(), 0, 0, cv::INTER_AREA);
    cv::resize(mask, mask, template_image.size(), 0, 0, cv::INTER_NEAREST);
  }
  cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
  if (cv::countNonZero(mask) < 400) return std::nullopt;
  cv::Mat w = cv::Mat::eye(3, 3, CV_32F);
  try {
    cv::findTransformECC(
        template_image, input, w, cv::MOTION_HOMOGRAPHY,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, max_iterations, 1e-5),
        mask, 3);
  } catch (const cv::Exception&) {
    return std::nullopt;  // did not converge
  }
  cv::Mat w64;
  w.convertTo(w64, CV_64F);
  const cv::Mat to_small = (cv::Mat_<double>(3, 3) << scale, 0, 0, 0, scale, 0, 0, 0, 1);
  const cv::Mat refined =
      Shift(*box).inv() * to_small.inv() * w64 * to_small * Shift(*box) * phone_from_camera;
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
