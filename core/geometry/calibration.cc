#include "core/geometry/calibration.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace camnav {

std::optional<std::string> ChessboardPattern::Check() const {
  if (columns < 3 || rows < 3 || columns > 50 || rows > 50) {
    return "the pattern needs 3 to 50 inner corners each way";
  }
  if (columns == rows) return "the pattern must not be square (its orientation would be unknown)";
  if (!(square_m > 0.0) || square_m > 1.0) return "square_m must be in (0, 1]";
  return std::nullopt;
}

std::optional<std::string> CalibrationOptions::Check() const {
  if (min_views < 3) return "min_views must be >= 3";
  if (k3_min_views < min_views) return "k3_min_views must be >= min_views";
  if (!(max_rms_px > 0.0)) return "max_rms_px must be > 0";
  return std::nullopt;
}

CalibrationResult CalibrateChessboard(const std::vector<cv::Mat>& images,
                                      const ChessboardPattern& pattern,
                                      const CalibrationOptions& options) {
  CalibrationResult r;
  const auto fail = [&](const char* code, std::string message) {
    r.ok = false;
    r.failure = code;
    r.message = std::move(message);
    return r;
  };
  if (auto bad = pattern.Check()) return fail("BAD_INPUT", "pattern: " + *bad);
  if (auto bad = options.Check()) return fail("BAD_INPUT", *bad);
  if (images.empty()) return fail("NOT_ENOUGH_VIEWS", "no photos");
  const cv::Size size = images.front().size();
  std::vector<cv::Point3f> board;
  for (int y = 0; y < pattern.rows; ++y) {
    for (int x = 0; x < pattern.columns; ++x) {
      board.emplace_back(static_cast<float>(x * pattern.square_m),
                         static_cast<float>(y * pattern.square_m), 0.0f);
    }
  }
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].size() != size) {
      return fail("SIZE_MISMATCH",
                  "photo " + std::to_string(i + 1) + " is " + std::to_string(images[i].cols) + "x" +
                      std::to_string(images[i].rows) + ", the first " + std::to_string(size.width) +
                      "x" + std::to_string(size.height));
    }
    cv::Mat grey;
    if (images[i].channels() == 1) {
      grey = images[i];
    } else {
      cv::cvtColor(images[i], grey, cv::COLOR_BGR2GRAY);
    }
    std::vector<cv::Point2f> corners;
    const bool found = cv::findChessboardCorners(
        grey, {pattern.columns, pattern.rows}, corners,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
    if (!found) {
      r.rejected.push_back(static_cast<int>(i));
      continue;
    }
    cv::cornerSubPix(grey, corners, {11, 11}, {-1, -1},
                     {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01});
    image_points.push_back(std::move(corners));
    object_points.push_back(board);
  }
  r.views = static_cast<int>(image_points.size());
  if (r.views < options.min_views) {
    return fail("NOT_ENOUGH_VIEWS", "the " + std::to_string(pattern.columns) + "x" +
                                        std::to_string(pattern.rows) + " chessboard was found in " +
                                        std::to_string(r.views) + " of " +
                                        std::to_string(images.size()) + " photos; at least " +
                                        std::to_string(options.min_views) + " are needed");
  }
  cv::Mat k, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  const int flags = r.views < options.k3_min_views ? cv::CALIB_FIX_K3 : 0;
  r.rms_px = cv::calibrateCamera(object_points, image_points, size, k, dist, rvecs, tvecs, flags);
  if (!(r.rms_px <= options.max_rms_px)) {
    return fail("POOR_FIT", "the corners fit the camera model poorly (" + std::to_string(r.rms_px) +
                                " px); take the photos again");
  }
  r.intrinsics.width = size.width;
  r.intrinsics.height = size.height;
  r.intrinsics.fx = k.at<double>(0, 0);
  r.intrinsics.fy = k.at<double>(1, 1);
  r.intrinsics.cx = k.at<double>(0, 2);
  r.intrinsics.cy = k.at<double>(1, 2);
  for (int i = 0; i < 5 && i < static_cast<int>(dist.total()); ++i) {
    r.intrinsics.distortion[static_cast<size_t>(i)] = dist.at<double>(i);
  }
  r.ok = true;
  return r;
}

}  // namespace camnav
