// SHA-256 against the FIPS 180-4 examples; the storage on a real SQLite file.
#include "server/storage.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "server/sha256.h"

namespace camnav::server {
namespace {

TEST(Sha256, KnownDigests) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  EXPECT_TRUE(ConstantTimeEqual(Sha256("x"), Sha256("x")));
  EXPECT_FALSE(ConstantTimeEqual(Sha256("x"), Sha256("y")));
}

TEST(Storage, VersionsOnARealFile) {
  char templ[] = "/tmp/camnav-storage-XXXXXX";
  ASSERT_NE(::mkdtemp(templ), nullptr);
  const std::filesystem::path dir(templ);
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "camnav.db").string();
  std::string error;
  {
    auto s = Storage::Open(path, error);
    ASSERT_TRUE(s) << error;
    EXPECT_FALSE(s->ActiveBuilding(error));
    EXPECT_EQ(s->AddBuildingVersion("b", "{\"v\": 1}", error), 1);
    EXPECT_EQ(s->AddBuildingVersion("b", "{\"v\": 1}", error), 1);  // the same text
    EXPECT_EQ(s->AddBuildingVersion("b", "{\"v\": 2}", error), 2);
    EXPECT_TRUE(s->ActivateBuildingVersion(1, error)) << error;
    EXPECT_FALSE(s->ActivateBuildingVersion(7, error));
    EXPECT_NE(error.find("no version 7"), std::string::npos);
  }
  auto s = Storage::Open(path, error);  // everything survived closing
  ASSERT_TRUE(s) << error;
  const auto active = s->ActiveBuilding(error);
  ASSERT_TRUE(active);
  EXPECT_EQ(active->first.version, 1);
  EXPECT_EQ(active->second, "{\"v\": 1}");
  const auto versions = s->BuildingVersions(error);
  ASSERT_EQ(versions.size(), 2u);
  EXPECT_TRUE(versions[0].active);
  EXPECT_FALSE(versions[1].active);
  EXPECT_EQ(versions[1].size_bytes, 8);
  EXPECT_EQ(s->BuildingText(2, error), "{\"v\": 2}");

  // Sessions and their trajectories; expiry deletes both.
  const std::vector<TrackPoint> points = {{0.0, "locating", "", 0, 0},
                                          {0.1, "tracking", "L2", 3, 4}};
  EXPECT_TRUE(s->RecordSession("s1", 1, "tracking", 2, points, error)) << error;
  EXPECT_TRUE(s->RecordSession("s1", 1, "arrived", 3, {}, error)) << error;
  EXPECT_EQ(s->SessionCount(error), 1);
  EXPECT_EQ(s->ExpireSessions(0, error), 0);  // nothing older than 1970
  EXPECT_EQ(s->ExpireSessions(int64_t{1} << 40, error), 1);
  EXPECT_EQ(s->SessionCount(error), 0);
  std::filesystem::remove_all(dir);
}

TEST(Storage, SemanticPointsPerVersion) {
  char templ[] = "/tmp/camnav-semantic-XXXXXX";
  ASSERT_NE(::mkdtemp(templ), nullptr);
  const std::filesystem::path dir(templ);
  std::string error;
  {
    auto storage = Storage::Open((dir / "camnav.db").string(), error);
    ASSERT_TRUE(storage) << error;
    ASSERT_TRUE(storage->AddSemanticPoints(
        1, {{"L2", {1, 2, 3}, {4, 5, 6}}, {"L2", {7, 8, 9}, {1, 1, 1}}}, error))
        << error;
    ASSERT_TRUE(storage->AddSemanticPoints(2, {{"L1", {0, 0, 0}, {1, 0, 0}}}, error)) << error;
  }
  auto storage = Storage::Open((dir / "camnav.db").string(), error);  // again, from the file
  ASSERT_TRUE(storage) << error;
  const auto one = storage->SemanticPoints(1, 100, error);
  EXPECT_TRUE(error.empty()) << error;
  ASSERT_EQ(one.size(), 2u);
  EXPECT_EQ(one[1].floor, "L2");
  EXPECT_EQ(one[1].position[2], 9.0);
  EXPECT_EQ(one[0].seen_from[1], 5.0);
  EXPECT_EQ(storage->SemanticPoints(1, 1, error).size(), 1u);  // at most max_points
  EXPECT_EQ(storage->SemanticPoints(2, 100, error).size(), 1u);
  EXPECT_TRUE(storage->SemanticPoints(3, 100, error).empty());
  std::filesystem::remove_all(dir);
}

TEST(Storage, RefusesAFileThatIsNotADatabase) {
  const auto path = std::filesystem::temp_directory_path() / "camnav-not-a-db.db";
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    std::fputs("this is not SQLite, not at all", f);
    std::fclose(f);
  }
  std::string error;
  EXPECT_FALSE(Storage::Open(path.string(), error));
  EXPECT_FALSE(error.empty());
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace camnav::server
