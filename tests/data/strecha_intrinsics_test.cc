// Relative pose on the real Strecha Herz-Jesu-P8 photos when the two cameras differ: the second
// image of each pair is rescaled and cropped, and its intrinsics changed to match. Skipped when
// the data set is not beside the project.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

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

json Cameras() {
  std::ifstream in(DataDir() + "/cameras.json");
  return json::parse(in)["cameras"];
}

struct PairError {
  bool ok = false;
  double rot_deg = 0.0, dir_deg = 0.0;
  int inliers = 0, views = 0;
};

PairError Solve(const View& v1, const View& v2, const ImagePairOptions& options = {}) {
  const ImagePairPose result =
      EstimateRelativePoseFromImages(v1.image, v1.k, v2.image, v2.k, options);
  PairError e;
  e.ok = result.pose.ok;
  if (!e.ok) return e;
  e.rot_deg =
      RotationAngleDeg(result.pose.rotation, v2.cam_from_world * v1.cam_from_world.transpose());
  e.dir_deg =
      DirectionAngleDeg(result.pose.translation, v2.cam_from_world * (v1.center - v2.center));
  e.inliers = result.pose.inliers;
  e.views = result.views;
  return e;
}

// The pairs rotated from 15 degrees to CAMNAV_STRECHA_MAX_ANGLE_DEG apart (22 by default: 7 of
// the 28 pairs; `ctest -L accuracy` runs all 16 of 15 degrees or more, up to 42).
double MaxAngleDeg() {
  const char* env = std::getenv("CAMNAV_STRECHA_MAX_ANGLE_DEG");
  return env != nullptr ? std::atof(env) : 22.0;
}

TEST(StrechaDifferentIntrinsics, RelativePoseOfRescaledCroppedPairs) {
  if (!std::filesystem::exists(DataDir() + "/cameras.json")) {
    GTEST_SKIP() << "no data set at " << DataDir();
  }
  const json cams = Cameras();
  std::vector<std::string> ids;
  for (const auto& [id, unused] : cams.items()) ids.push_back(id);
  int pairs = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    for (size_t j = i + 1; j < ids.size(); ++j) {
      const View v1 = Load(cams, ids[i]);
      const View plain2 = Load(cams, ids[j]);
      const double angle = RotationAngleDeg(plain2.cam_from_world * v1.cam_from_world.transpose(),
                                            Eigen::Matrix3d::Identity());
      if (angle < 15.0 || angle > MaxAngleDeg()) continue;
      ++pairs;
      const std::string name = ids[i] + "-" + ids[j];
      const PairError e = Solve(v1, Rescaled(plain2, 0.7, cv::Rect(60, 40, 900, 620)));
      ASSERT_TRUE(e.ok) << name;
      RecordProperty(name, std::to_string(e.rot_deg) + "/" + std::to_string(e.dir_deg));
      std::cout << name << " (second image 0.7x, cropped): rotation error " << e.rot_deg
                << " deg, direction error " << e.dir_deg << " deg, " << e.inliers << " inliers, "
                << e.views << " view(s)\n";
      EXPECT_LE(e.rot_deg, 0.5) << name;
      EXPECT_LE(e.dir_deg, 1.5) << name;
    }
  }
  EXPECT_GT(pairs, 0) << "no pair rotated 15 to " << MaxAngleDeg() << " degrees apart";
}

// The widest pair (42 degrees) needs the sideways-compressed views: without them it finds no
// pose, or a wrong one.
TEST(StrechaDifferentIntrinsics, TheWidestPairNeedsTheCompressedViews) {
  if (!std::filesystem::exists(DataDir() + "/cameras.json")) {
    GTEST_SKIP() << "no data set at " << DataDir();
  }
  const json cams = Cameras();
  const View v1 = Load(cams, "0000"), v2 = Load(cams, "0007");
  const PairError with = Solve(v1, v2);
  ASSERT_TRUE(with.ok);
  EXPECT_EQ(with.views, 3);
  EXPECT_LE(with.rot_deg, 0.5);
  EXPECT_LE(with.dir_deg, 1.5);
  ImagePairOptions plain;
  plain.view_tilts.clear();
  const PairError without = Solve(v1, v2, plain);
  EXPECT_TRUE(!without.ok || without.rot_deg > 0.5);
}

// The widest pair with its second image rescaled needs the inliers refined by their patches:
// without them its pose is over a degree off.
TEST(StrechaDifferentIntrinsics, TheWidestRescaledPairNeedsThePatches) {
  if (!std::filesystem::exists(DataDir() + "/cameras.json")) {
    GTEST_SKIP() << "no data set at " << DataDir();
  }
  const json cams = Cameras();
  const View v1 = Load(cams, "0000");
  const View v2 = Rescaled(Load(cams, "0007"), 0.7, cv::Rect(60, 40, 900, 620));
  const PairError with = Solve(v1, v2);
  ASSERT_TRUE(with.ok);
  EXPECT_LE(with.rot_deg, 0.5);
  EXPECT_LE(with.dir_deg, 1.5);
  ImagePairOptions plain;
  plain.refine_by_patches = false;
  const PairError without = Solve(v1, v2, plain);
  EXPECT_TRUE(!without.ok || without.rot_deg > 0.5) << without.rot_deg;
}

}  // namespace
}  // namespace camnav
