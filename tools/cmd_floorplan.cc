// camnav floorplan --building B --out PNG [--floor ID]: draws a floor's areas and walls as the
// raster plan the building file's floor image refers to (same px_per_m and origin_px).
#include <algorithm>
#include <iostream>
#include <limits>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "config/building_loader.h"
#include "tools/commands.h"

namespace camnav::tools {
namespace {

cv::Scalar AreaColour(const std::string& category, size_t index) {
  static const cv::Scalar kPalette[] = {{232, 218, 196}, {200, 228, 205}, {196, 214, 240},
                                        {230, 205, 225}, {205, 235, 240}, {215, 215, 235}};
  if (category == "corridor") return {238, 238, 238};
  return kPalette[index % std::size(kPalette)];
}

int RunFloorplan(const std::string& building_path, const std::string& floor_id,
                 const std::string& out_path, double px_per_m_arg) {
  config::LoadOptions options;
  options.check_files = false;
  const auto result = config::LoadBuildingFile(building_path, options);
  if (!result.ok()) {
    std::cerr << building_path << ": not a valid building file (run camnav check)\n";
    return kBadInput;
  }
  const Building& b = *result.building;
  const auto floor = floor_id.empty() ? std::optional<size_t>(0) : b.FindFloor(floor_id);
  if (!floor) {
    std::cerr << "--floor: unknown floor \"" << floor_id << "\"\n";
    return kBadInput;
  }
  const auto box = b.FloorBounds(*floor);
  if (!box) {
    std::cerr << "floor \"" << b.floors()[*floor].id << "\" has nothing to draw\n";
    return kCannotDo;
  }
  const auto& [lo, hi] = *box;
  FloorImage geometry;
  if (b.floors()[*floor].image && px_per_m_arg <= 0.0) {
    geometry = *b.floors()[*floor].image;
  } else {
    geometry.px_per_m = px_per_m_arg > 0.0 ? px_per_m_arg : 25.0;
    geometry.origin_px = geometry.px_per_m * Eigen::Vector2d(1.0 - lo.x(), hi.y() + 1.0);
  }
  const Eigen::Vector2d far = geometry.PixelFromFloor({hi.x() + 1.0, lo.y() - 1.0});
  cv::Mat image(std::max(1, static_cast<int>(far.y())), std::max(1, static_cast<int>(far.x())),
                CV_8UC3, cv::Scalar(255, 255, 255));
  auto pixel = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2d q = geometry.PixelFromFloor(p);
    return cv::Point(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())));
  };
  for (size_t i = 0; i < b.areas().size(); ++i) {
    const Area& a = b.areas()[i];
    if (a.floor != *floor) continue;
    std::vector<cv::Point> poly;
    for (const auto& p : a.polygon) poly.push_back(pixel(p));
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{poly}, AreaColour(a.category, i),
                 cv::LINE_AA);
  }
  for (const auto& w : b.walls()) {
    if (w.floor != *floor) continue;
    for (size_t i = 0; i + 1 < w.polyline.size(); ++i) {
      cv::line(image, pixel(w.polyline[i]), pixel(w.polyline[i + 1]), cv::Scalar(60, 60, 60),
               std::max(2, static_cast<int>(geometry.px_per_m * 0.15)), cv::LINE_AA);
    }
  }
  for (const Area& a : b.areas()) {
    if (a.floor != *floor) continue;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : a.polygon) c += p;
    c /= static_cast<double>(a.polygon.size());
    int baseline = 0;
    const double scale = 0.5;
    const cv::Size size = cv::getTextSize(a.name, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
    const cv::Point at = pixel(c) - cv::Point(size.width / 2, -size.height / 2);
    cv::putText(image, a.name, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(70, 70, 70), 1,
                cv::LINE_AA);
  }
  if (!cv::imwrite(out_path, image)) {
    std::cerr << "--out: cannot write " << out_path << "\n";
    return kBadInput;
  }
  std::cout << "wrote " << out_path << " (" << image.cols << "x" << image.rows << " px, px_per_m "
            << geometry.px_per_m << ", origin_px [" << geometry.origin_px.x() << ", "
            << geometry.origin_px.y() << "])\n";
  return kOk;
}

}  // namespace

void AddFloorplanCommand(CLI::App& app, CommandContext& context) {
  auto* cmd = app.add_subcommand("floorplan", "Draw a floor's areas and walls as a PNG plan");
  struct Args {
    std::string building, floor, out;
    double px_per_m = 0.0;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--building", args->building, "Building file")->required();
  cmd->add_option("--floor", args->floor, "Floor id (default: the first floor)");
  cmd->add_option("--out", args->out, "PNG file to write")->required();
  cmd->add_option("--px-per-m", args->px_per_m,
                  "Scale; default: the floor image's, or 25 when the floor has none");
  cmd->callback([&context, args] {
    context.exit_code = RunFloorplan(args->building, args->floor, args->out, args->px_per_m);
  });
}

}  // namespace camnav::tools
