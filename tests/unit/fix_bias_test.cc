// The test for a track the fixes keep pulling one way, on innovations drawn from known
// distributions.
#include "core/vo/fix_bias.h"

#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace camnav {
namespace {

// Fixes at 10 a second whose innovations scatter about `mean` with `sigma` per axis; returns
// how many of them found a bias, and the last bias found.
int Stream(const Eigen::Vector2d& mean, double sigma, int fixes,
           std::optional<Eigen::Vector2d>* last, unsigned seed = 1, FixBiasOptions o = {}) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  FixBias bias(o);
  int found = 0;
  for (int i = 0; i < fixes; ++i) {
    const auto b = bias.Add(0.1 * i, mean + Eigen::Vector2d(noise(rng), noise(rng)), sigma * sigma);
    if (b) ++found;
    *last = b;
  }
  return found;
}

TEST(FixBias, InnovationsAsTheirSpreadSaysFindNone) {
  // 2,000 windows of fixes that scatter as their variance says: a false alarm is 1 in 1000.
  std::optional<Eigen::Vector2d> last;
  EXPECT_LE(Stream(Eigen::Vector2d::Zero(), 0.2, 2000, &last, 7), 10);
}

TEST(FixBias, AStreakOfFixesPullingOneWayIsTheTracksBias) {
  // The track 0.3 m behind fixes that each are within 0.2 m (1 sigma) of where they say.
  std::optional<Eigen::Vector2d> last;
  // (The sum's chi-square grows as 2.25 per fix: beyond 13.8 from the 7th on average.)
  const int found = Stream(Eigen::Vector2d(0.3, 0.0), 0.2, 20, &last);
  EXPECT_GE(found, 5);
  ASSERT_TRUE(last.has_value());
  EXPECT_NEAR(last->x(), 0.3, 0.1);
  EXPECT_NEAR(last->y(), 0.0, 0.1);
}

TEST(FixBias, TooFewFixesOrAnOldStreakFindNone) {
  FixBias bias;
  EXPECT_FALSE(bias.Add(0.0, {1.0, 0.0}, 0.01).has_value());
  EXPECT_FALSE(bias.Add(0.1, {1.0, 0.0}, 0.01).has_value());  // 2 < min_fixes
  EXPECT_TRUE(bias.Add(0.2, {1.0, 0.0}, 0.01).has_value());
  // 5 s later the streak is out of the window: one fix alone says nothing.
  EXPECT_FALSE(bias.Add(5.2, {1.0, 0.0}, 0.01).has_value());
  bias.Clear();
  EXPECT_FALSE(bias.Add(5.3, {1.0, 0.0}, 0.01).has_value());
  EXPECT_FALSE(bias.Add(5.4, {1.0, 0.0}, 0.01).has_value());
}

TEST(FixBias, AClockThatGoesBackStartsTheWindowAgain) {
  FixBias bias;
  for (int i = 0; i < 5; ++i) bias.Add(10.0 + 0.1 * i, {1.0, 0.0}, 0.01);
  EXPECT_TRUE(bias.Add(10.5, {1.0, 0.0}, 0.01).has_value());
  // A new session's clock (or a replay from its start): the streak before it is not counted.
  EXPECT_FALSE(bias.Add(0.0, {1.0, 0.0}, 0.01).has_value());
  EXPECT_FALSE(bias.Add(0.1, {1.0, 0.0}, 0.01).has_value());
  EXPECT_TRUE(bias.Add(0.2, {1.0, 0.0}, 0.01).has_value());
}

TEST(FixBias, OffAndBadInputFindNone) {
  FixBiasOptions off;
  off.window_s = 0.0;
  std::optional<Eigen::Vector2d> last;
  EXPECT_EQ(Stream(Eigen::Vector2d(1.0, 0.0), 0.1, 20, &last, 1, off), 0);
  FixBias bias;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 5; ++i) {
    EXPECT_FALSE(bias.Add(0.1 * i, {nan, 0.0}, 0.01).has_value());
    EXPECT_FALSE(bias.Add(0.1 * i, {1.0, 0.0}, 0.0).has_value());
    EXPECT_FALSE(bias.Add(0.1 * i, {1.0, 0.0}, std::numeric_limits<double>::infinity()));
  }
}

TEST(FixBias, OptionsAreChecked) {
  EXPECT_FALSE(FixBiasOptions{}.Check().has_value());
  FixBiasOptions o;
  o.window_s = -1;
  EXPECT_EQ(o.Check(), "window_s must be >= 0");
  o = {};
  o.window_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(o.Check(), "window_s must be >= 0");
  o = {};
  o.min_fixes = 1;
  EXPECT_EQ(o.Check(), "min_fixes must be >= 2");
  o = {};
  o.chi2 = 0;
  EXPECT_EQ(o.Check(), "chi2 must be > 0");
}

}  // namespace
}  // namespace camnav
