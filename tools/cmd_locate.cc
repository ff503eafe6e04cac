// camnav locate --building B --phone-image IMG --phone-intrinsics K.json
//   [--camera-image CAM_ID=IMG ...] [--method anchor|isat|auto] [--gravity GX,GY,GZ] [--json]
//   (docs/interfaces.md)
#include <chrono>
#include <iostream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "config/building_loader.h"
#include "config/nav_json.h"
#include "config/vocabulary_file.h"
#include "media/camera_source.h"
#include "tools/commands.h"
#include "tools/image_checks.h"
#include "tools/locate_pipeline.h"

namespace camnav::tools {
namespace {

using nlohmann::json;

struct LocateArgs {
  std::string building, phone_image, phone_intrinsics, method = "auto", features = "brisk";
  std::vector<std::string> camera_images;
  std::vector<double> gravity;
  std::string vocabulary;
  bool json = false;
};

int Fail(bool as_json, int code, const std::string& error, const std::string& message) {
  return ReportFailure("locate", as_json, code, error, message);
}

int RunLocate(const LocateArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  const auto method = ParseLocateMethod(a.method);
  if (!method) {
    return Fail(a.json, kBadInput, "BAD_OPTION",
                "--method " + a.method + " is not available (anchor, isat, auto)");
  }
  std::optional<Eigen::Vector3d> gravity;
  if (!a.gravity.empty()) {
    if (a.gravity.size() != 3) {
      return Fail(a.json, kBadInput, "BAD_OPTION", "--gravity must be three numbers GX,GY,GZ");
    }
    gravity = Eigen::Vector3d(a.gravity[0], a.gravity[1], a.gravity[2]);
    if (const auto bad = CheckGravity(gravity)) {
      return Fail(a.json, kBadInput, "BAD_OPTION", "--gravity: " + *bad);
    }
  }
  LocateOptions options;
  std::string vocabulary_error;
  options.vocabulary = config::LoadVocabularyOption(a.vocabulary, vocabulary_error);
  if (!vocabulary_error.empty()) {
    return Fail(a.json, kBadInput, "BAD_OPTION", "--vocabulary: " + vocabulary_error);
  }
  const auto loaded = config::LoadBuildingFile(a.building);
  if (!loaded.ok()) {
    std::string message;
    for (const auto& e : loaded.errors) message += (message.empty() ? "" : "; ") + e.ToString();
    return Fail(a.json, kBadInput, "BAD_BUILDING", a.building + ": " + message);
  }
  const Building& b = *loaded.building;
  std::vector<config::Problem> problems;
  const auto k = config::LoadIntrinsicsFile(a.phone_intrinsics, problems);
  if (!k) {
    return Fail(a.json, kBadInput, "BAD_INTRINSICS",
                "--phone-intrinsics: " + (problems.empty() ? "" : problems[0].ToString()));
  }
  const cv::Mat phone = cv::imread(a.phone_image, cv::IMREAD_GRAYSCALE);
  if (phone.empty()) {
    return Fail(a.json, kBadInput, "BAD_IMAGE", "--phone-image: cannot read " + a.phone_image);
  }
  if (const auto bad = SizeMismatch(phone, *k, "--phone-image")) {
    return Fail(a.json, kBadInput, "SIZE_MISMATCH", *bad);
  }
  std::map<size_t, cv::Mat> frames;
  for (const std::string& spec : a.camera_images) {
    const size_t eq = spec.find('=');
    if (eq == std::string::npos) {
      return Fail(a.json, kBadInput, "BAD_OPTION", "--camera-image must be CAM_ID=IMAGE: " + spec);
    }
    const auto cam = b.FindCamera(spec.substr(0, eq));
    if (!cam) {
      return Fail(a.json, kBadInput, "UNKNOWN_CAMERA",
                  "--camera-image: no camera \"" + spec.substr(0, eq) + "\" in the building");
    }
    cv::Mat img = cv::imread(spec.substr(eq + 1), cv::IMREAD_GRAYSCALE);
    if (img.empty()) {
      return Fail(a.json, kBadInput, "BAD_IMAGE",
                  "--camera-image: cannot read " + spec.substr(eq + 1));
    }
    frames[*cam] = std::move(img);
  }
  if (a.camera_images.empty()) {
    for (size_t c = 0; c < b.cameras().size(); ++c) {
      cv::Mat frame = media::FirstFrame(b.cameras()[c].source);
      if (frame.empty()) {
        std::cerr << "camnav locate: camera " << b.cameras()[c].id << ": no frame from "
                  << b.cameras()[c].source_redacted << "\n";
        continue;
      }
      frames[c] = std::move(frame);
    }
  }
  for (const auto& [c, img] : frames) {
    const auto bad =
        SizeMismatch(img, b.cameras()[c].intrinsics, "camera " + b.cameras()[c].id + "'s frame");
    if (bad) return Fail(a.json, kBadInput, "SIZE_MISMATCH", *bad);
  }
  const auto type = ParseFeatureType(a.features);
  if (!type) return Fail(a.json, kBadInput, "BAD_OPTION", "--features must be brisk, orb or sift");
  options.phone_features.type = *type;
  LocateReport timings;
  const Fix fix = LocateImage(b, phone, *k, PrepareFrames(b, frames, options, {*method}), gravity,
                              *method, options, &timings);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (!fix.ok) return Fail(a.json, kCannotDo, fix.failure, fix.message);
  json out = config::FixJson(b, fix);
  out["stages_ms"]["features"] = timings.phone_features_ms;
  out["elapsed_ms"] = ms;
  if (a.json) {
    std::cout << out.dump() << "\n";
  } else {
    std::cout << "at (" << fix.position_in_floor.x() << ", " << fix.position_in_floor.y() << ") on "
              << b.floors()[fix.floor].id << ", facing " << fix.heading_deg << " deg, in "
              << (fix.area ? b.areas()[*fix.area].name : "no area") << " (" << fix.inliers
              << " inliers, " << b.pois()[*fix.poi].id << " seen by " << b.cameras()[*fix.camera].id
              << ")\n";
  }
  return kOk;
}

}  // namespace

void AddLocateCommand(CLI::App& app, CommandContext& context) {
  auto* cmd = app.add_subcommand("locate", "Place one phone image on the floorplan");
  auto a = std::make_shared<LocateArgs>();
  cmd->add_option("--building", a->building, "Building file")->required();
  cmd->add_option("--phone-image", a->phone_image, "Phone image")->required();
  cmd->add_option("--phone-intrinsics", a->phone_intrinsics, "Its intrinsics (JSON)")->required();
  cmd->add_option("--camera-image", a->camera_images,
                  "CAM_ID=IMAGE, a camera's current frame (default: read from its source)");
  cmd->add_option("--gravity", a->gravity,
                  "GX,GY,GZ: the phone's gravity reading (m/s^2, phone camera axes)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--method", a->method, "anchor, isat or auto")->capture_default_str();
  cmd->add_option("--vocabulary", a->vocabulary,
                  "Vocabulary file for camera selection (default: the shipped one; none: off)");
  cmd->add_option("--features", a->features, "brisk, orb or sift")->capture_default_str();
  cmd->add_flag("--json", a->json, "Print one JSON document");
  cmd->callback([&context, a] { context.exit_code = RunLocate(*a); });
}

}  // namespace camnav::tools
