// Sub-pixel refinement of matches by their patches, on a texture seen through a known homography
// at 0.7 of its scale: the matches' pixels are put up to 1.5 px off and must come back.
#include "core/features/patch_refine.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/geometry/median.h"

namespace camnav {
namespace {

Eigen::Vector2d Apply(const cv::Matx33d& h, const Eigen::Vector2d& p) {
  const cv::Vec3d q = h * cv::Vec3d(p.x(), p.y(), 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

struct Scene {
  cv::Mat fine, coarse;
  cv::Matx33d coarse_from_fine;
  std::vector<Eigen::Vector2d> in_fine;  // true pixels, a grid over the middle of the view
};

// A blurred noise texture and its view shrunk to 0.7, turned by 6 degrees and foreshortened.
Scene MakeScene() {
  Scene s;
  cv::Mat noise(480, 640, CV_8U);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(noise, s.fine, cv::Size(0, 0), 2.0);
  cv::normalize(s.fine, s.fine, 0, 255, cv::NORM_MINMAX);
  const double a = 6.0 * CV_PI / 180.0, k = 0.7;
  s.coarse_from_fine = cv::Matx33d(k * std::cos(a), -k * std::sin(a), 60, k * std::sin(a),
                                   k * std::cos(a), 20, 2e-5, 1e-5, 1.0);
  cv::Mat blurred;
  cv::GaussianBlur(s.fine, blurred, cv::Size(0, 0), 0.8 * std::sqrt(1.0 / (k * k) - 1.0));
  cv::warpPerspective(blurred, s.coarse, cv::Mat(s.coarse_from_fine), cv::Size(520, 420),
                      cv::INTER_LINEAR);
  for (int y = 120; y <= 360; y += 30) {
    for (int x = 140; x <= 500; x += 30)
      s.in_fine.emplace_back(x + 0.37 * (y % 7), y + 0.21 * (x % 5));
  }
  return s;
}

TEST(PatchRefine, MatchesOffByPixelsComeBackToATenthOfAPixel) {
  const Scene s = MakeScene();
  std::vector<Eigen::Vector2d> truth_fine = s.in_fine, fine = s.in_fine, coarse;
  cv::RNG rng(11);
  for (Eigen::Vector2d& p : fine)
    p += Eigen::Vector2d(rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5));
  for (const Eigen::Vector2d& p : s.in_fine) coarse.push_back(Apply(s.coarse_from_fine, p));
  std::vector<bool> use(fine.size(), true);
  use[0] = false;  // left as it came
  const std::vector<Eigen::Vector2d> fine_before = fine;
  // Image 1 the fine view: its pixels move; then the other way round: image 2's pixels move.
  for (bool fine_first : {true, false}) {
    std::vector<Eigen::Vector2d> p1 = fine_first ? fine : coarse;
    std::vector<Eigen::Vector2d> p2 = fine_first ? coarse : fine;
    const PatchRefineResult r = fine_first ? RefineMatchesByPatches(s.fine, s.coarse, use, p1, p2)
                                           : RefineMatchesByPatches(s.coarse, s.fine, use, p1, p2);
    const std::vector<Eigen::Vector2d>& moved = fine_first ? p1 : p2;
    const std::vector<Eigen::Vector2d>& kept = fine_first ? p2 : p1;
    EXPECT_EQ(r.tried, static_cast<int>(fine.size()) - 1);
    EXPECT_GE(r.moved, r.tried * 9 / 10);
    std::vector<double> before, after;
    for (size_t i = 1; i < fine.size(); ++i) {
      before.push_back((fine_before[i] - truth_fine[i]).norm());
      after.push_back((moved[i] - truth_fine[i]).norm());
      EXPECT_EQ(kept[i], coarse[i]) << "the coarser view's pixel stays";
    }
    EXPECT_EQ(moved[0], fine_before[0]) << "a match not in use is not touched";
    EXPECT_GT(Median(before), 0.8);
    EXPECT_LT(Median(after), 0.1) << (fine_first ? "image 1 fine" : "image 2 fine");
  }
}

TEST(PatchRefine, AWrongMatchOrAPlainPatchIsLeftAsItWas) {
  Scene s = MakeScene();
  s.fine(cv::Rect(260, 180, 80, 80)).setTo(cv::Scalar(128));  // a blank square around (300, 210)
  std::vector<Eigen::Vector2d> fine = s.in_fine, coarse;
  for (const Eigen::Vector2d& p : s.in_fine) coarse.push_back(Apply(s.coarse_from_fine, p));
  // A wrong match: its pixel in the fine view 40 px from the right one.
  const size_t wrong = 20;
  fine[wrong] += Eigen::Vector2d(40, 0);
  size_t blank = fine.size();
  for (size_t i = 0; i < fine.size(); ++i) {
    if ((fine[i] - Eigen::Vector2d(300, 210)).norm() < 15) blank = i;
  }
  ASSERT_LT(blank, fine.size());
  const std::vector<Eigen::Vector2d> before = fine;
  RefineMatchesByPatches(s.fine, s.coarse, std::vector<bool>(fine.size(), true), fine, coarse);
  EXPECT_EQ(fine[wrong], before[wrong]);
  EXPECT_EQ(fine[blank], before[blank]);
}

TEST(PatchRefine, OptionsAndInputsAreChecked) {
  EXPECT_FALSE(PatchRefineOptions().Check().has_value());
  PatchRefineOptions o;
  o.radius_px = 1;
  EXPECT_TRUE(o.Check().has_value());
  o = PatchRefineOptions();
  o.neighbours = 2;
  EXPECT_TRUE(o.Check().has_value());
  o = PatchRefineOptions();
  o.min_correlation = 0;
  EXPECT_TRUE(o.Check().has_value());
  o = PatchRefineOptions();
  o.max_shift_px = 0;
  EXPECT_TRUE(o.Check().has_value());
  // Bad options, a colour image or sizes that do not agree: nothing moves.
  const Scene s = MakeScene();
  std::vector<Eigen::Vector2d> p1 = s.in_fine, p2;
  for (const Eigen::Vector2d& p : s.in_fine) p2.push_back(Apply(s.coarse_from_fine, p));
  const std::vector<bool> all(p1.size(), true);
  o.max_shift_px = 0;
  EXPECT_EQ(RefineMatchesByPatches(s.fine, s.coarse, all, p1, p2, o).tried, 0);
  cv::Mat colour;
  cv::cvtColor(s.fine, colour, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(RefineMatchesByPatches(colour, s.coarse, all, p1, p2).tried, 0);
  EXPECT_EQ(RefineMatchesByPatches(s.fine, s.coarse, std::vector<bool>(3, true), p1, p2).tried, 0);
  EXPECT_EQ(p1, s.in_fine);
}

}  // namespace
}  // namespace camnav
