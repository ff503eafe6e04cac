// A camera's intrinsics from photos of a chessboard (OpenCV's calibration): what the web
// client's "calibrate this phone" sends. The corners are found in each photo, refined to
// sub-pixel, and the camera matrix and distortion (k1, k2, p1, p2, and k3 with 8 views or more)
// fitted to all of them.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/geometry/camera.h"

namespace camnav {

struct ChessboardPattern {
  int columns = 9;  // inner corners along a row (a board of 10 x 7 squares: 9 x 6)
  int rows = 6;     // inner corners along a column
  double square_m = 0.025;

  std::optional<std::string> Check() const;
};

struct CalibrationOptions {
  int min_views = 3;        // photos in which the whole pattern is found
  int k3_min_views = 8;     // fewer: k3 is held at 0
  double max_rms_px = 2.0;  // a worse fit is refused (the pattern was misread)

  std::optional<std::string> Check() const;
};

struct CalibrationResult {
  bool ok = false;
  std::string failure;  // NOT_ENOUGH_VIEWS, SIZE_MISMATCH, POOR_FIT, BAD_INPUT
  std::string message;
  Intrinsics intrinsics;
  double rms_px = 0.0;        // reprojection error over all corners
  int views = 0;              // photos used
  std::vector<int> rejected;  // indices of photos where the pattern was not found
};

// `images` are BGR or grey photos of one camera, all of the same size.
CalibrationResult CalibrateChessboard(const std::vector<cv::Mat>& images,
                                      const ChessboardPattern& pattern,
                                      const CalibrationOptions& options = {});

}  // namespace camnav
