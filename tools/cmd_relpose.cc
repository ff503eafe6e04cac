// camnav relpose --image1 A --intrinsics1 K1.json --image2 B --intrinsics2 K2.json [--json]:
// relative pose of camera 2 with respect to camera 1 from two images taken by cameras with
// different intrinsics (docs/interfaces.md).
#include <chrono>
#include <iostream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "config/building_loader.h"
#include "core/features/image_pair.h"
#include "tools/commands.h"
#include "tools/image_checks.h"

namespace camnav::tools {
namespace {

using nlohmann::json;

struct RelposeArgs {
  std::string image1, image2, intrinsics1, intrinsics2, features = "brisk";
  int max_features = ImagePairOptions().features.max_features;
  double threshold_px = ImagePairOptions().pose.ransac_threshold_px;
  bool no_refine = false;
  bool no_views = false;
  bool no_patches = false;
  bool json = false;
};

int Fail(bool as_json, int code, const std::string& error, const std::string& message) {
  return ReportFailure("relpose", as_json, code, error, message);
}

int RunRelpose(const RelposeArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<config::Problem> problems;
  const auto k1 = config::LoadIntrinsicsFile(a.intrinsics1, problems);
  const auto k2 = config::LoadIntrinsicsFile(a.intrinsics2, problems);
  if (!k1 || !k2) {
    std::string message;
    for (const auto& p : problems) message += (message.empty() ? "" : "; ") + p.ToString();
    return Fail(a.json, kBadInput, "BAD_INTRINSICS", "--intrinsics: " + message);
  }
  const auto type = ParseFeatureType(a.features);
  if (!type) return Fail(a.json, kBadInput, "BAD_OPTION", "--features must be brisk, orb or sift");
  const cv::Mat img1 = cv::imread(a.image1, cv::IMREAD_GRAYSCALE);
  const cv::Mat img2 = cv::imread(a.image2, cv::IMREAD_GRAYSCALE);
  if (img1.empty())
    return Fail(a.json, kBadInput, "BAD_IMAGE", "--image1: cannot read " + a.image1);
  if (img2.empty())
    return Fail(a.json, kBadInput, "BAD_IMAGE", "--image2: cannot read " + a.image2);
  for (const auto& bad :
       {SizeMismatch(img1, *k1, "--image1"), SizeMismatch(img2, *k2, "--image2")}) {
    if (bad) return Fail(a.json, kBadInput, "SIZE_MISMATCH", *bad);
  }
  ImagePairOptions options;
  options.features.type = *type;
  options.features.max_features = a.max_features;
  options.pose.ransac_threshold_px = a.threshold_px;
  options.pose.refine = !a.no_refine;
  if (a.no_views) options.view_tilts.clear();
  options.refine_by_patches = !a.no_patches;
  if (const auto bad = options.Check()) return Fail(a.json, kBadInput, "BAD_OPTION", *bad);
  const ImagePairPose result = EstimateRelativePoseFromImages(img1, *k1, img2, *k2, options);
  const RelativePose& pose = result.pose;
  if (!pose.ok) return Fail(a.json, kCannotDo, pose.failure, pose.message);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  json r = json::array();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.push_back(pose.rotation(i, j));
  }
  const json out = {
      {"ok", true},
      {"R_2_from_1", r},
      {"t_2_from_1", {pose.translation.x(), pose.translation.y(), pose.translation.z()}},
      {"matches", pose.matches},
      {"inliers", pose.inliers},
      {"median_error_px", pose.median_error_px},
      {"features", {result.features1, result.features2}},
      {"views", result.views},
      {"refined", result.refined},
      {"elapsed_ms", ms}};
  if (a.json) {
    std::cout << out.dump() << "\n";
  } else {
    std::cout << "R_2_from_1 " << r.dump() << "\nt_2_from_1 " << out["t_2_from_1"].dump() << "\n"
              << pose.inliers << " inliers of " << pose.matches << " matches, median error "
              << pose.median_error_px << " px\n";
  }
  return kOk;
}

}  // namespace

void AddRelposeCommand(CLI::App& app, CommandContext& context) {
  auto* cmd = app.add_subcommand("relpose", "Relative pose of camera 2 w.r.t. camera 1");
  auto a = std::make_shared<RelposeArgs>();
  cmd->add_option("--image1", a->image1, "First image")->required();
  cmd->add_option("--intrinsics1", a->intrinsics1, "Its intrinsics (JSON)")->required();
  cmd->add_option("--image2", a->image2, "Second image")->required();
  cmd->add_option("--intrinsics2", a->intrinsics2, "Its intrinsics (JSON)")->required();
  cmd->add_option("--features", a->features, "brisk, orb or sift")->capture_default_str();
  cmd->add_option("--max-features", a->max_features, "Features per image")->capture_default_str();
  cmd->add_option("--threshold-px", a->threshold_px, "RANSAC threshold")->capture_default_str();
  cmd->add_flag("--no-refine", a->no_refine, "Skip the Sampson-error refinement");
  cmd->add_flag("--no-views", a->no_views,
                "Never fall back on sideways-compressed views of the images (wide baselines)");
  cmd->add_flag(
      "--no-patches", a->no_patches,
      "Keep the keypoints' pixels (no sub-pixel refinement of the inliers by their patches)");
  cmd->add_flag("--json", a->json, "Print one JSON document");
  cmd->callback([&context, a] { context.exit_code = RunRelpose(*a); });
}

}  // namespace camnav::tools
