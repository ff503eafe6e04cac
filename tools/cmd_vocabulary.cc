// camnav vocabulary --out FILE [--images DIR ...] [--exclude NAME ...] [--features N]
//   [--branching K] [--levels L]: trains the visual vocabulary for camera selection on the
// photos in DIR (default: Debian's opencv-doc sample photos, without those camnav sim paints
// its buildings with, so that the suites are never part of the training).
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "config/scenario.h"
#include "config/vocabulary_file.h"
#include "core/features/features.h"
#include "tools/commands.h"
#include "tools/sim_textures.h"

namespace camnav::tools {
namespace {

namespace fs = std::filesystem;

struct VocabularyArgs {
  std::string out;
  std::vector<std::string> images, exclude;
  int features = 1000;
  VocabularyOptions options;
};

int RunVocabulary(const VocabularyArgs& a) {
  std::vector<std::string> dirs = a.images;
  std::set<std::string> exclude(a.exclude.begin(), a.exclude.end());
  if (dirs.empty()) {
    dirs.push_back(config::kOpenCvSampleDir);
    for (const char* n : kDefaultLogos) exclude.insert(n);
    for (const char* n : kDefaultClothes) exclude.insert(n);
    exclude.insert(kDefaultWallPhoto);
    exclude.insert(kDefaultFloorPhoto);
  }
  if (auto bad = a.options.Check()) {
    std::cerr << "camnav vocabulary: " << *bad << "\n";
    return kBadInput;
  }
  std::vector<std::string> files;
  for (const std::string& dir : dirs) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if ((ext == ".jpg" || ext == ".jpeg" || ext == ".png") &&
          !exclude.count(e.path().filename().string())) {
        files.push_back(e.path().string());
      }
    }
    if (ec) {
      std::cerr << "camnav vocabulary: --images " << dir << ": " << ec.message() << "\n";
      return kBadInput;
    }
  }
  std::sort(files.begin(), files.end());
  FeatureOptions features;
  features.max_features = a.features;
  std::vector<cv::Mat> descriptors;
  size_t total = 0;
  for (const std::string& f : files) {
    const cv::Mat img = cv::imread(f, cv::IMREAD_GRAYSCALE);
    if (img.empty() || img.cols < 64 || img.rows < 64) continue;
    Features x = ExtractFeatures(img, features);
    total += x.size();
    descriptors.push_back(x.descriptors);
  }
  std::string error;
  const auto v = Vocabulary::Train(descriptors, a.options, error);
  if (!v) {
    std::cerr << "camnav vocabulary: " << error << "\n";
    return kBadInput;
  }
  if (!config::SaveVocabularyFile(*v, a.out, error)) {
    std::cerr << "camnav vocabulary: " << error << "\n";
    return kInternalError;
  }
  std::cout << "wrote " << a.out << ": " << v->words() << " words (BRISK, " << a.options.branching
            << "^" << a.options.levels << ") from " << total << " features of "
            << descriptors.size() << " photos\n";
  return kOk;
}

}  // namespace

void AddVocabularyCommand(CLI::App& app, CommandContext& context) {
  auto* cmd = app.add_subcommand("vocabulary", "Train the visual vocabulary for camera selection");
  auto a = std::make_shared<VocabularyArgs>();
  cmd->add_option("--out", a->out, "Vocabulary file to write")->required();
  cmd->add_option("--images", a->images, "Folder of photos (may repeat; default opencv-doc's)");
  cmd->add_option("--exclude", a->exclude, "File names to leave out");
  cmd->add_option("--features", a->features, "BRISK features per photo")
      ->check(CLI::Range(50, 20000))
      ->capture_default_str();
  cmd->add_option("--branching", a->options.branching, "Children per node")->capture_default_str();
  cmd->add_option("--levels", a->options.levels, "Depth of the tree")->capture_default_str();
  cmd->callback([&context, a] { context.exit_code = RunVocabulary(*a); });
}

}  // namespace camnav::tools
