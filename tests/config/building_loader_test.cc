#include "config/building_loader.h"

#include <cmath>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config/building_json.h"
#include "core/geometry/camera.h"
#include "tests/config/test_support.h"

namespace camnav {
namespace {

using nlohmann::json;

json Base() {
  std::ifstream in(testing::SourcePath("tests/config/good/base.json"));
  return json::parse(in);
}

config::LoadResult Load(const json& doc) {
  auto options = testing::FixedEnvOptions();
  options.base_dir = testing::SourcePath("tests/config/good");
  return config::LoadBuildingText(doc.dump(), options);
}

std::string Describe(const config::LoadResult& r) {
  std::string out;
  for (const auto& p : r.errors) out += "\n error: " + p.ToString();
  for (const auto& p : r.warnings) out += "\n warning: " + p.ToString();
  return out;
}

TEST(BuildingLoader, DemoBuildingLoadsWithoutWarnings) {
  const auto result =
      config::LoadBuildingFile(testing::SourcePath("floorplans/demo/building.json"));
  ASSERT_TRUE(result.ok()) << Describe(result);
  EXPECT_TRUE(result.warnings.empty()) << Describe(result);
  const Building& b = *result.building;
  EXPECT_EQ(b.id(), "demo-office");
  EXPECT_GE(b.cameras().size(), 2u);
  EXPECT_GE(b.pois().size(), 3u);
  const auto summary = config::Summarize(b);
  EXPECT_GE(summary.destinations, 5u);
  ASSERT_TRUE(b.floors()[0].image.has_value());
  EXPECT_TRUE(b.floors()[0].image->path.find("floorplans/demo/l2.png") != std::string::npos);
}

TEST(BuildingLoader, BaseLoadsAndResolvesEverything) {
  const auto result = Load(Base());
  ASSERT_TRUE(result.ok()) << Describe(result);
  EXPECT_TRUE(result.warnings.empty()) << Describe(result);
  const Building& b = *result.building;
  ASSERT_EQ(b.floors().size(), 2u);
  EXPECT_DOUBLE_EQ(b.floors()[1].height_m, 3.0);  // default
  // The repeated closing point of the office polygon is dropped.
  EXPECT_EQ(b.areas()[1].polygon.size(), 4u);
  // Link lengths default to the straight distance; given ones are kept.
  EXPECT_NEAR(b.links()[0].length_m, std::hypot(4.0, 10.0), 1e-12);
  EXPECT_DOUBLE_EQ(b.links()[1].length_m, 8.5);
  EXPECT_FALSE(b.links()[2].accessible);
  EXPECT_EQ(b.landmarks()[b.links()[2].to].id, "stairs-2");
  const auto desk = b.FindLandmark("desk");
  ASSERT_TRUE(desk);
  EXPECT_EQ(b.landmarks()[*desk].area, b.FindArea("hall"));
  EXPECT_EQ(b.AreaAt(0, {5.0, 5.0}), b.FindArea("hall"));
  EXPECT_EQ(b.AreaAt(0, {50.0, 5.0}), std::nullopt);
}

TEST(BuildingLoader, ResolvesEnvCredentialsAndRedactsThem) {
  const auto result = Load(Base());
  ASSERT_TRUE(result.ok()) << Describe(result);
  const Camera& cam = result.building->cameras()[0];
  EXPECT_EQ(cam.source, "rtsp://viewer:s3cret@127.0.0.1:8554/hall");
  EXPECT_EQ(cam.source_redacted, "rtsp://***@127.0.0.1:8554/hall");
  const std::string public_view = config::PublicBuildingJson(*result.building).dump();
  EXPECT_EQ(public_view.find("s3cret"), std::string::npos);
  EXPECT_EQ(public_view.find("viewer"), std::string::npos);
  EXPECT_EQ(public_view.find("rtsp"), std::string::npos);
}

TEST(BuildingLoader, WarnsAboutPasswordsWrittenInTheFile) {
  json doc = Base();
  doc["cameras"][0]["source"] = "rtsp://admin:hunter2@127.0.0.1/hall";
  const auto result = Load(doc);
  ASSERT_TRUE(result.ok());
  ASSERT_EQ(result.warnings.size(), 1u) << Describe(result);
  EXPECT_EQ(result.warnings[0].path, "/cameras/0/source");
  EXPECT_EQ(result.building->cameras()[0].source_redacted, "rtsp://***@127.0.0.1/hall");
}

TEST(BuildingLoader, CameraPoseFromRotationMatchesTheFormat) {
  const auto result = Load(Base());
  ASSERT_TRUE(result.ok());
  const Camera& cam = result.building->cameras()[0];
  ASSERT_TRUE(cam.cam_from_floor);
  // The camera centre maps to the camera origin.
  EXPECT_LT((*cam.cam_from_floor * cam.position_in_floor).norm(), 1e-12);
  // The desk sign's centre projects inside its view polygon.
  const Poi& poi = result.building->pois()[0];
  const auto pixel = ProjectToPixel(cam.intrinsics, *cam.cam_from_floor * poi.position_in_floor);
  ASSERT_TRUE(pixel);
  EXPECT_TRUE(PolygonContains(poi.views[0].region_px, *pixel));
}

TEST(BuildingLoader, AcceptsCamFromFloorMatrix) {
  json doc = Base();
  doc["cameras"][0].erase("rotation");
  // Looking east, level: rows r = (0,-1,0), d = (0,0,-1), f = (1,0,0).
  doc["cameras"][0]["cam_from_floor"] = {0, -1, 0, 0, 0, -1, 1, 0, 0};
  doc["pois"] = json::array();
  const auto result = Load(doc);
  ASSERT_TRUE(result.ok()) << Describe(result);
  const auto& pose = *result.building->cameras()[0].cam_from_floor;
  const Eigen::Vector3d ahead = pose * Eigen::Vector3d(5.5, 0.5, 2.8);
  EXPECT_NEAR(ahead.z(), 5.0, 1e-12);
  EXPECT_NEAR(ahead.x(), 0.0, 1e-12);
}

TEST(BuildingLoader, ListsEveryProblemNotJustTheFirst) {
  json doc = Base();
  doc["cameras"][0]["intrinsics"]["fx"] = -1;
  doc["links"][0]["to"] = "nowhere";
  doc["areas"][0]["floor"] = "L7";
  doc["pois"][0]["landmark"] = "void";
  const auto result = Load(doc);
  EXPECT_FALSE(result.ok());
  std::set<std::string> paths;
  for (const auto& p : result.errors) paths.insert(p.path);
  EXPECT_TRUE(paths.count("/cameras/0/intrinsics/fx")) << Describe(result);
  EXPECT_TRUE(paths.count("/links/0/to")) << Describe(result);
  EXPECT_TRUE(paths.count("/areas/0/floor")) << Describe(result);
  EXPECT_TRUE(paths.count("/pois/0/landmark")) << Describe(result);
}

TEST(BuildingLoader, ABrokenElementIsReportedOnceNotAtEveryReference) {
  // The demo building: its lobby area is named by landmarks, its lobby camera by POI views.
  std::ifstream in(testing::SourcePath("floorplans/demo/building.json"));
  json doc = json::parse(in);
  doc["areas"][0]["polygon"] = {{0, 0}, {1, 1}};
  doc["cameras"][0]["intrinsics"]["fx"] = -1;
  doc["landmarks"][2]["position"] = "here";  // lobby-j, the end of several links
  auto options = testing::FixedEnvOptions();
  options.base_dir = testing::SourcePath("floorplans/demo");
  const auto result = config::LoadBuildingText(doc.dump(), options);
  std::vector<std::string> paths;
  for (const auto& p : result.errors) paths.push_back(p.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"/areas/0/polygon", "/landmarks/2/position",
                                             "/cameras/0/intrinsics/fx"}))
      << Describe(result);
}

TEST(BuildingLoader, EscapesJsonPointerSegments) {
  json doc = Base();
  doc["pois"][0]["views"] = {{"cam/a~b", {{1, 1}, {20, 1}, {20, 20}}}};
  const auto result = Load(doc);
  ASSERT_FALSE(result.errors.empty());
  EXPECT_EQ(result.errors[0].path, "/pois/0/views/cam~1a~0b");
}

TEST(BuildingLoader, ResolvesFileSourcesRelativeToTheBuildingFile) {
  json doc = Base();
  doc["cameras"][0]["source"] = "file:footage/%05d.png";
  const auto result = Load(doc);
  ASSERT_TRUE(result.ok()) << Describe(result);
  EXPECT_EQ(result.building->cameras()[0].source,
            "file:" + testing::SourcePath("tests/config/good/footage/%05d.png"));
  EXPECT_TRUE(result.warnings.empty()) << "image sequences are not checked for existence";
  doc["cameras"][0]["source"] = "file:missing.mp4";
  const auto missing = Load(doc);
  ASSERT_TRUE(missing.ok());
  ASSERT_EQ(missing.warnings.size(), 1u);
  EXPECT_EQ(missing.warnings[0].path, "/cameras/0/source");
}

TEST(BuildingLoader, RefusesOversizedInputBeforeParsing) {
  config::LoadOptions options;
  options.max_bytes = 100;
  const auto result = config::LoadBuildingText(std::string(101, ' '), options);
  ASSERT_EQ(result.errors.size(), 1u);
  EXPECT_NE(result.errors[0].message.find("limit"), std::string::npos);
}

TEST(BuildingLoader, ReportsParseErrorsWithLineAndColumn) {
  const auto result = config::LoadBuildingText("{\n  \"format\": ,\n}");
  ASSERT_EQ(result.errors.size(), 1u);
  EXPECT_NE(result.errors[0].message.find("line 2"), std::string::npos) << result.errors[0].message;
}

TEST(BuildingLoader, MissingFileIsAClearError) {
  const auto result = config::LoadBuildingFile("/nonexistent/building.json");
  ASSERT_EQ(result.errors.size(), 1u);
  EXPECT_NE(result.errors[0].message.find("cannot read /nonexistent/building.json"),
            std::string::npos);
}

TEST(BuildingLoader, WarnsWhenAPoiDoesNotProjectIntoItsView) {
  json doc = Base();
  doc["pois"][0]["views"]["cam-hall"] = {{1000, 600}, {1200, 600}, {1200, 700}, {1000, 700}};
  const auto result = Load(doc);
  ASSERT_TRUE(result.ok()) << Describe(result);
  ASSERT_EQ(result.warnings.size(), 1u) << Describe(result);
  EXPECT_EQ(result.warnings[0].path, "/pois/0/views/cam-hall");
  EXPECT_NE(result.warnings[0].message.find("projects to pixel"), std::string::npos);
}

TEST(LoadOptions, CheckNamesTheBadOption) {
  config::LoadOptions options;
  EXPECT_FALSE(options.Check());
  options.max_depth = 1;
  ASSERT_TRUE(options.Check());
  EXPECT_NE(options.Check()->find("max_depth"), std::string::npos);
}

}  // namespace
}  // namespace camnav
