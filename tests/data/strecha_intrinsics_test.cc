// Relative pose on the real Strecha Herz-Jesu-P8 photos when the two cameras differ: the second
// image of each pair is rescaled and cropped, and its intrinsics changed to match. Skipped when
// the data set is not beside the project.
#include <filesystem>
#include <fstream>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/features/image_pair.h"
#include "core/geometry/two_view.h"

namespace camnav {
namespace {

using nlohmann::json;

struct View {
  cv::Mat image;
  Intrinsics k;
  Eigen::Matrix3d cam_from_world;
  Eigen::Vector3d center;
};

std::string DataDir() { return std::string(CAMNAV_SHARED_DATA) + "/strecha-herzjesu-p8"; }

View Load(const json& cams, const std::string& id) {
  const json& c = cams[id];
  View v;
  v.image = cv::imread(DataDir() + "/" + c["image"].get<std::string>(), cv::IMREAD_GRAYSCALE);
  const json& k = c["intrinsics"];
  v.k.width = k["width"];
  v.k.height = k["height"];
  v.k.fx = k["fx"];
  v.k.fy = k["fy"];
  v.k.cx = k["cx"];
  v.k.cy = k["cy"];
  for (size_t i = 0; i < 9; ++i) {
    v.cam_from_world(static_cast<int>(i / 3), static_cast<int>(i % 3)) = c["cam_from_world_R"][i];
  }
  for (size_t i = 0; i < 3; ++i) v.center[static_cast<int>(i)] = c["center_in_world"][i];
  return v;
}

// Scales by `s`, then crops `crop` (in scaled pixels): another camera looking the same way.
View Rescaled(const View& v, double s, const cv::Rect& crop) {
  View out = v;
  cv::Mat scaled;
  cv::resize(v.image, scaled, cv::Size(), s, s, cv::INTER_AREA);
  out.image = scaled(crop).clone();
  // Pixel centres: x' = s (x + 0.5) - 0.5 - crop.x.
  out.k.fx = v.k.fx * s;
  out.k.fy = v.k.fy * s;
  out.k.cx = s * (v.k.cx + 0.5) - 0.5 - crop.x;
  out.k.cy = s * (v.k.cy + 0.5) - 0.5 - crop.y;
  out.k.width = crop.width;
  out.k.height = crop.height;
  return out;
}

TEST(StrechaDifferentIntrinsics, RelativePoseOfRescaledCroppedPairs) {
  if (!std::filesystem::exists(DataDir() + "/cameras.json")) {
    GTEST_SKIP() << "no data set at " << DataDir();
  }
  std::ifstream in(DataDir() + "/cameras.json");
  const json cams = json::parse(in)["cameras"];
  // Pairs rotated 15-22 degrees apart (the wider ones are reported by the accuracy run).
  const std::pair<const char*, const char*> pairs[] = {
      {"0000", "0003"}, {"0001", "0003"}, {"0001", "0004"}, {"0002", "0005"},
      {"0002", "0006"}, {"0003", "0006"}, {"0004", "0007"}};
  for (const auto& [a, b] : pairs) {
    const View v1 = Load(cams, a);
    const View v2 = Rescaled(Load(cams, b), 0.7, cv::Rect(60, 40, 900, 620));
    const ImagePairPose result = EstimateRelativePoseFromImages(v1.image, v1.k, v2.image, v2.k);
    ASSERT_TRUE(result.pose.ok) << a << "-" << b << ": " << result.pose.message;
    const Eigen::Matrix3d r_gt = v2.cam_from_world * v1.cam_from_world.transpose();
    const Eigen::Vector3d t_gt = v2.cam_from_world * (v1.center - v2.center);
    const double rot_err = RotationAngleDeg(result.pose.rotation, r_gt);
    const double dir_err = DirectionAngleDeg(result.pose.translation, t_gt);
    RecordProperty(std::string(a) + "-" + b,
                   std::to_string(rot_err) + "/" + std::to_string(dir_err));
    std::cout << a << "-" << b << " (second image 0.7x, cropped): rotation error " << rot_err
              << " deg, direction error " << dir_err << " deg, " << result.pose.inliers
              << " inliers\n";
    EXPECT_LE(rot_err, 0.5) << a << "-" << b;
    EXPECT_LE(dir_err, 1.5) << a << "-" << b;
  }
}

}  // namespace
}  // namespace camnav
