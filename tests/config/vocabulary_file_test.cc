// The vocabulary file: the shipped one loads, broken files are refused with their path named.
#include "config/vocabulary_file.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace camnav::config {
namespace {

namespace fs = std::filesystem;

TEST(VocabularyFile, TheShippedVocabularyLoadsAndRoundTrips) {
  std::string error;
  const auto v = LoadVocabularyFile(DefaultVocabularyPath(), error);
  ASSERT_TRUE(v) << error;
  EXPECT_EQ(v->descriptor_bytes(), 64);  // BRISK
  EXPECT_GT(v->words(), 1000u);
  const std::string copy = (fs::temp_directory_path() / "camnav-vocabulary-copy.voc").string();
  ASSERT_TRUE(SaveVocabularyFile(*v, copy, error)) << error;
  const auto back = LoadVocabularyFile(copy, error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(back->Serialize(), v->Serialize());
  std::remove(copy.c_str());
}

TEST(VocabularyFile, RefusesMissingCorruptAndUnwritableFiles) {
  std::string error;
  EXPECT_FALSE(LoadVocabularyFile("/nonexistent/x.voc", error));
  EXPECT_NE(error.find("/nonexistent/x.voc: cannot read"), std::string::npos);
  const std::string bad = (fs::temp_directory_path() / "camnav-vocabulary-bad.voc").string();
  std::ofstream(bad) << "not a vocabulary at all";
  error.clear();
  EXPECT_FALSE(LoadVocabularyFile(bad, error));
  EXPECT_NE(error.find(bad + ": not a camnav vocabulary"), std::string::npos);
  std::remove(bad.c_str());
  const auto v = LoadVocabularyFile(DefaultVocabularyPath(), error);
  ASSERT_TRUE(v);
  error.clear();
  EXPECT_FALSE(SaveVocabularyFile(*v, "/nonexistent/dir/v.voc", error));
  EXPECT_NE(error.find("cannot write"), std::string::npos);
}

TEST(VocabularyFile, RefusesFilesOverTheSizeLimit) {
  const std::string big = (fs::temp_directory_path() / "camnav-vocabulary-big.voc").string();
  {
    std::ofstream out(big, std::ios::binary);
    out.seekp((256u << 20) + 1);  // sparse: one byte past 256 MiB
    out.put('\0');
  }
  std::string error;
  EXPECT_FALSE(LoadVocabularyFile(big, error));
  EXPECT_NE(error.find("larger than 256 MiB"), std::string::npos);
  std::remove(big.c_str());
}

}  // namespace
}  // namespace camnav::config
