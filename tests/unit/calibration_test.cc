// Chessboard calibration on OpenCV's own sample photos (Debian's opencv-doc: left01..14.jpg, a
// 9 x 6 board), against the intrinsics shipped with them (left_intrinsics.yml).
#include "core/geometry/calibration.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>

namespace camnav {
namespace {

const std::filesystem::path kData = "/usr/share/doc/opencv-doc/examples/data";

std::vector<cv::Mat> LeftPhotos() {
  std::vector<cv::Mat> out;
  for (int i = 1; i <= 14; ++i) {
    const auto path = kData / cv::format("left%02d.jpg", i);
    if (std::filesystem::exists(path)) out.push_back(cv::imread(path.string()));
  }
  return out;
}

TEST(Calibration, MatchesTheIntrinsicsShippedWithOpenCVsSamplePhotos) {
  const auto photos = LeftPhotos();
  ASSERT_GE(photos.size(), 10u) << "opencv-doc's sample photos are missing (install-deps)";
  cv::FileStorage fs((kData / "left_intrinsics.yml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat k;
  fs["camera_matrix"] >> k;
  const CalibrationResult r = CalibrateChessboard(photos, {9, 6, 0.025});
  ASSERT_TRUE(r.ok) << r.failure << ": " << r.message;
  EXPECT_EQ(r.views, static_cast<int>(photos.size()));
  EXPECT_LT(r.rms_px, 0.6);
  EXPECT_EQ(r.intrinsics.width, 640);
  EXPECT_NEAR(r.intrinsics.fx, k.at<double>(0, 0), 0.01 * k.at<double>(0, 0));
  EXPECT_NEAR(r.intrinsics.fy, k.at<double>(1, 1), 0.01 * k.at<double>(1, 1));
  EXPECT_NEAR(r.intrinsics.cx, k.at<double>(0, 2), 3.0);
  EXPECT_NEAR(r.intrinsics.cy, k.at<double>(1, 2), 3.0);
  EXPECT_NEAR(r.intrinsics.distortion[0], -0.266, 0.03);  // strong barrel distortion
  EXPECT_FALSE(r.intrinsics.Check());
}

TEST(Calibration, RefusesWhatItCannotUse) {
  auto photos = LeftPhotos();
  ASSERT_GE(photos.size(), 3u);
  // The wrong pattern is found in none of them.
  const CalibrationResult wrong = CalibrateChessboard(photos, {7, 5, 0.025});
  EXPECT_FALSE(wrong.ok);
  EXPECT_EQ(wrong.failure, "NOT_ENOUGH_VIEWS");
  EXPECT_EQ(wrong.rejected.size(), photos.size());
  // Blank photos: rejected one by one.
  std::vector<cv::Mat> two = {photos[0], photos[1], cv::Mat(480, 640, CV_8UC1, cv::Scalar(128))};
  const CalibrationResult few = CalibrateChessboard(two, {9, 6, 0.025});
  EXPECT_EQ(few.failure, "NOT_ENOUGH_VIEWS");
  EXPECT_EQ(few.rejected, std::vector<int>{2});
  EXPECT_NE(few.message.find("found in 2 of 3 photos"), std::string::npos) << few.message;
  photos.push_back(cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(0)));
  EXPECT_EQ(CalibrateChessboard(photos, {9, 6, 0.025}).failure, "SIZE_MISMATCH");
  EXPECT_EQ(CalibrateChessboard({}, {9, 6, 0.025}).failure, "NOT_ENOUGH_VIEWS");
  EXPECT_EQ(CalibrateChessboard(photos, {6, 6, 0.025}).failure, "BAD_INPUT");
  // The options' limits, each named.
  EXPECT_NE((ChessboardPattern{2, 6, 0.025}).Check()->find("3 to 50"), std::string::npos);
  EXPECT_NE((ChessboardPattern{9, 6, 0.0}).Check()->find("square_m"), std::string::npos);
  CalibrationOptions o;
  o.min_views = 2;
  EXPECT_NE(o.Check()->find("min_views"), std::string::npos);
  o = {};
  o.k3_min_views = 2;
  EXPECT_NE(o.Check()->find("k3_min_views"), std::string::npos);
  o = {};
  o.max_rms_px = 0.0;
  EXPECT_NE(o.Check()->find("max_rms_px"), std::string::npos);
  // A fit worse than allowed is refused: the same photos against an impossible limit.
  o = {};
  o.max_rms_px = 0.01;
  const CalibrationResult poor = CalibrateChessboard(LeftPhotos(), {9, 6, 0.025}, o);
  EXPECT_EQ(poor.failure, "POOR_FIT");
  EXPECT_FALSE(poor.ok);
}

}  // namespace
}  // namespace camnav
