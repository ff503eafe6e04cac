#include "server/http_router.h"

#include <boost/beast/http/field.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config/building_loader.h"
#include "tests/config/test_support.h"

namespace camnav::server {
namespace {

namespace http = boost::beast::http;
using nlohmann::json;

class RouterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto loaded = config::LoadBuildingFile(testing::SourcePath("tests/config/good/base.json"),
                                                 testing::FixedEnvOptions());
    ASSERT_TRUE(loaded.ok());
    state_.building = loaded.building;
    const auto demo =
        config::LoadBuildingFile(testing::SourcePath("floorplans/demo/building.json"));
    ASSERT_TRUE(demo.ok());
    demo_.building = demo.building;
    demo_.web_root = testing::SourcePath("web");
  }
  static Response Get(const AppState& state, const std::string& target,
                      http::verb verb = http::verb::get) {
    Request req{verb, target, 11};
    return HandleRequest(req, state);
  }
  AppState state_;
  AppState demo_;
};

TEST_F(RouterTest, HealthEndpoints) {
  EXPECT_EQ(Get(state_, "/livez").result(), http::status::ok);
  const auto ready = Get(state_, "/readyz");
  EXPECT_EQ(ready.result(), http::status::ok);
  EXPECT_EQ(json::parse(ready.body())["building"], "test-two-floors");
  AppState empty;
  EXPECT_EQ(Get(empty, "/readyz").result(), http::status::service_unavailable);
  EXPECT_EQ(Get(empty, "/api/v1/building").result(), http::status::service_unavailable);
}

TEST_F(RouterTest, PublicBuildingHasNoCameraSources) {
  const auto res = Get(state_, "/api/v1/building");
  ASSERT_EQ(res.result(), http::status::ok);
  EXPECT_EQ(res[http::field::content_type], "application/json");
  const json body = json::parse(res.body());
  EXPECT_EQ(body["id"], "test-two-floors");
  EXPECT_EQ(body["cameras"][0]["id"], "cam-hall");
  EXPECT_FALSE(body["cameras"][0].contains("source"));
  EXPECT_EQ(res.body().find("s3cret"), std::string::npos);
}

TEST_F(RouterTest, ServesFloorImagesAndStaticFiles) {
  const auto image = Get(demo_, "/api/v1/floors/L2/image");
  ASSERT_EQ(image.result(), http::status::ok);
  EXPECT_EQ(image[http::field::content_type], "image/png");
  EXPECT_EQ(image.body().substr(1, 3), "PNG");
  EXPECT_EQ(Get(demo_, "/api/v1/floors/L9/image").result(), http::status::not_found);
  const auto index = Get(demo_, "/");
  ASSERT_EQ(index.result(), http::status::ok);
  EXPECT_NE(index[http::field::content_type].find("text/html"), std::string::npos);
  EXPECT_EQ(Get(demo_, "/no-such-file.js").result(), http::status::not_found);
}

TEST_F(RouterTest, RefusesPathTraversal) {
  for (const char* target :
       {"/../CMakeLists.txt", "/%2e%2e/CMakeLists.txt", "/a/../../x", "/..\\x"}) {
    const auto res = Get(demo_, target);
    EXPECT_EQ(res.result(), http::status::bad_request) << target;
  }
}

TEST_F(RouterTest, UnknownRoutesAndMethodsAreJsonErrors) {
  const auto missing = Get(state_, "/api/v1/nothing");
  EXPECT_EQ(missing.result(), http::status::not_found);
  EXPECT_EQ(json::parse(missing.body())["error"]["code"], "NOT_FOUND");
  const auto post = Get(state_, "/api/v1/building", http::verb::post);
  EXPECT_EQ(post.result(), http::status::method_not_allowed);
  EXPECT_EQ(json::parse(post.body())["error"]["code"], "METHOD_NOT_ALLOWED");
}

}  // namespace
}  // namespace camnav::server
