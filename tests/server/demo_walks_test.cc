#include "server/demo_walks.h"

#include <filesystem>
#include <fstream>
#include <random>

#include <boost/beast/http/field.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config/building_loader.h"
#include "server/http_router.h"
#include "tests/config/test_support.h"

namespace camnav::server {
namespace {

namespace fs = std::filesystem;
namespace http = boost::beast::http;
using nlohmann::json;

// A folder shaped like `camnav sim`'s output: manifest, building, intrinsics, two frames,
// sensors, and a truth file that must never be served.
class DemoWalksTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() / ("camnav-demo-walks-" + std::to_string(std::random_device{}()));
    fs::create_directories(dir_ / "phone" / "w1");
    fs::create_directories(dir_ / "truth");
    Write("building.json", R"({"id": "demo-office"})");
    Write("phone/intrinsics.json",
          R"({"width": 640, "height": 480, "fx": 520, "fy": 520, "cx": 320, "cy": 240})");
    Write("phone/w1/00000.jpg", "\xff\xd8 frame zero");
    Write("phone/w1/00001.jpg", "\xff\xd8 frame one");
    Write("phone/w1/sensors.jsonl",
          "{\"frame\":0,\"t\":0,\"gravity\":[0,9.8,0.5],\"attitude\":[1,0,0,0],\"steps\":0}\n"
          "{\"frame\":1,\"t\":0.1,\"gravity\":[0.1,9.7,0.6],\"attitude\":[0.6,0.8,0,0],"
          "\"steps\":1}\n");
    Write("truth/w1.jsonl", "{\"position\": [1, 2, 3]}\n");
    manifest_ = {{"format", "camnav.sim/1"},
                 {"building", "building.json"},
                 {"sequences",
                  {{{"id", "w1"},
                    {"kind", "walk"},
                    {"frames", "phone/w1/%05d.jpg"},
                    {"count", 2},
                    {"fps", 10.0},
                    {"to", "Reception"},
                    {"intrinsics", "phone/intrinsics.json"},
                    {"sensors", "phone/w1/sensors.jsonl"},
                    {"truth", "truth/w1.jsonl"}},
                   {{"id", "p1"}, {"kind", "pose"}, {"frames", "phone/p1/%05d.jpg"}}}}};
  }
  void TearDown() override { fs::remove_all(dir_); }

  void Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
  }
  std::variant<DemoWalks, std::string> Load() {
    Write("manifest.json", manifest_.dump());
    return LoadDemoWalks(dir_.string());
  }
  std::string Problem() {
    const auto loaded = Load();
    const auto* bad = std::get_if<std::string>(&loaded);
    return bad ? *bad : std::string("(loaded)");
  }

  fs::path dir_;
  json manifest_;
};

TEST_F(DemoWalksTest, LoadsTheWalksAndServesTheirFrames) {
  auto loaded = Load();
  ASSERT_TRUE(std::holds_alternative<DemoWalks>(loaded)) << std::get<std::string>(loaded);
  AppState state;
  state.demo = std::make_shared<const DemoWalks>(std::get<DemoWalks>(std::move(loaded)));
  ASSERT_EQ(state.demo->walks.size(), 1u);  // the pose sequence is not a walk
  const auto get = [&](const std::string& target) {
    Request req{http::verb::get, target, 11};
    return HandleRequest(req, state);
  };
  // Without a building the API answers NOT_READY; demo walks are served with one only.
  const auto building =
      config::LoadBuildingFile(testing::SourcePath("floorplans/demo/building.json"));
  ASSERT_TRUE(building.ok());
  state.building = building.building;
  const auto list = get("/api/v1/demo/walks");
  ASSERT_EQ(list.result(), http::status::ok) << list.body();
  const json body = json::parse(list.body());
  EXPECT_EQ(body["building"], "demo-office");
  EXPECT_EQ(body["walks"][0]["id"], "w1");
  EXPECT_EQ(body["walks"][0]["to"], "Reception");
  EXPECT_EQ(body["walks"][0]["frames"], 2);
  EXPECT_EQ(body["walks"][0]["intrinsics"]["fx"], 520.0);
  EXPECT_EQ(body["walks"][0]["gravity"][1][2], 0.6);
  EXPECT_EQ(body["walks"][0]["attitude"][1][1], 0.8);
  EXPECT_EQ(body["walks"][0]["steps"][1], 1.0);
  EXPECT_EQ(list.body().find("truth"), std::string::npos);

  const auto frame = get("/api/v1/demo/walks/w1/frames/1");
  ASSERT_EQ(frame.result(), http::status::ok);
  EXPECT_EQ(frame[http::field::content_type], "image/jpeg");
  EXPECT_EQ(frame.body(), "\xff\xd8 frame one");
  for (const char* target :
       {"/api/v1/demo/walks/w1/frames/2", "/api/v1/demo/walks/w1/frames/-1",
        "/api/v1/demo/walks/w1/frames/1x", "/api/v1/demo/walks/w1/frames/",
        "/api/v1/demo/walks/nope/frames/0", "/api/v1/demo/walks/..%2ftruth/frames/0",
        "/api/v1/demo/walks/w1/truth", "/api/v1/demo/walks/w1", "/api/v1/demo/other"}) {
    const auto res = get(target);
    EXPECT_EQ(res.result(), http::status::not_found) << target;
    EXPECT_NE(res.body().find("\"code\""), std::string::npos) << target;
  }
  // Without --demo-walks: an empty list, and no frames.
  AppState none;
  none.building = state.building;
  Request req{http::verb::get, "/api/v1/demo/walks", 11};
  const auto off = HandleRequest(req, none);
  EXPECT_EQ(off.result(), http::status::ok);
  EXPECT_EQ(json::parse(off.body())["walks"], json::array());
  Request frame_req{http::verb::get, "/api/v1/demo/walks/w1/frames/0", 11};
  const auto no_frame = HandleRequest(frame_req, none);
  EXPECT_EQ(no_frame.result(), http::status::not_found);
  EXPECT_NE(no_frame.body().find("NO_DEMO"), std::string::npos);
}

TEST_F(DemoWalksTest, NamesWhatIsWrong) {
  EXPECT_NE(LoadDemoWalks((dir_ / "missing").string()).index(), 0u);
  Write("manifest.json", "{");
  EXPECT_NE(std::get<std::string>(LoadDemoWalks(dir_.string())).find("not JSON"),
            std::string::npos);

  json good = manifest_;
  manifest_["format"] = "camnav.scenario/1";
  EXPECT_NE(Problem().find("not a camnav.sim/1 manifest"), std::string::npos);
  manifest_ = good;
  manifest_["sequences"][0]["frames"] = "../../etc/%05d.jpg";
  EXPECT_NE(Problem().find("/sequences/0/frames"), std::string::npos);
  manifest_["sequences"][0]["frames"] = "phone/w1/%d%d.jpg";
  EXPECT_NE(Problem().find("/sequences/0/frames"), std::string::npos);
  manifest_ = good;
  manifest_["sequences"][0]["id"] = "a/b";
  EXPECT_NE(Problem().find("/sequences/0/id"), std::string::npos);
  manifest_ = good;
  manifest_["sequences"][0]["count"] = 0;
  EXPECT_NE(Problem().find("/sequences/0/count"), std::string::npos);
  manifest_ = good;
  manifest_["sequences"][0]["fps"] = -1;
  EXPECT_NE(Problem().find("/sequences/0/fps"), std::string::npos);
  manifest_ = good;
  manifest_["sequences"][0]["count"] = 3;  // the sensors file has 2 lines
  EXPECT_NE(Problem().find("2 lines for 3 frames"), std::string::npos);
  manifest_ = good;
  Write("phone/w1/sensors.jsonl",
        "{\"frame\":0,\"gravity\":[0,9.8,0.5],\"attitude\":[1,0,0,0]}\n"
        "{\"frame\":1,\"gravity\":[0,9.8,0.5],\"attitude\":[2,0,0,0]}\n");
  EXPECT_NE(Problem().find("sensors.jsonl:2: attitude: attitude must be a unit quaternion"),
            std::string::npos)
      << Problem();
  Write("phone/w1/sensors.jsonl",
        "{\"frame\":0,\"gravity\":[0,9.8,0.5],\"attitude\":[1,0,0,0]}\n"
        "{\"frame\":1,\"gravity\":[0,9.8,0.5]}\n");
  EXPECT_NE(Problem().find("1 lines with an attitude for 2 frames"), std::string::npos);
  Write("phone/w1/sensors.jsonl",
        "{\"frame\":0,\"gravity\":[0,9.8,0.5],\"steps\":0}\n"
        "{\"frame\":1,\"gravity\":[0,9.8,0.5]}\n");
  EXPECT_NE(Problem().find("1 lines with steps for 2 frames"), std::string::npos) << Problem();
  Write("phone/w1/sensors.jsonl",
        "{\"frame\":0,\"gravity\":[0,9.8,0.5],\"steps\":0}\n"
        "{\"frame\":1,\"gravity\":[0,9.8,0.5],\"steps\":-1}\n");
  EXPECT_NE(Problem().find("sensors.jsonl:2: steps"), std::string::npos) << Problem();
  Write("phone/intrinsics.json", R"({"width": 640, "height": 480, "fx": -5, "fy": 520,
                                     "cx": 320, "cy": 240})");
  EXPECT_NE(Problem().find("intrinsics.json"), std::string::npos);
  manifest_["sequences"] = json::array();
  EXPECT_NE(Problem().find("no walks"), std::string::npos);
}

}  // namespace
}  // namespace camnav::server
