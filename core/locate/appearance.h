// Appearance check shared by the localization methods: does what the phone sees look like what
// the camera sees, once the camera's view is warped into the phone frame?
#pragma once

#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace camnav {

// Normalised cross-correlation, in [-1, 1], between `phone` and `camera` warped into it by the
// homography `phone_from_camera` (3x3, CV_64F), over `region_in_camera` (a polygon of camera
// pixels) where the warped camera frame covers the phone frame. Both images grey, 8-bit; -1 when
// the overlap is under 200 pixels or either side is flat.
double WarpedNcc(const cv::Mat& camera, const cv::Mat& phone_from_camera,
                 const std::vector<cv::Point2f>& region_in_camera, const cv::Mat& phone);

// Refines `phone_from_camera` by aligning the warped camera region with the phone frame
// (enhanced correlation coefficient, a homography): sub-pixel agreement over every pixel of the
// region instead of a few keypoints. Empty when the alignment does not converge or would move the
// region's corners by more than `max_shift_px`.
std::optional<cv::Mat> AlignWarped(const cv::Mat& camera, const cv::Mat& phone_from_camera,
                                   const std::vector<cv::Point2f>& region_in_camera,
                                   const cv::Mat& phone, double max_shift_px, int max_iterations);

}  // namespace camnav
