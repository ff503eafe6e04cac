// The vocabulary tree: training, words, scores, and the file format's checks.
#include "core/place/vocabulary.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace camnav {
namespace {

// Descriptors around `clusters` random centres, a few bits flipped each.
cv::Mat Clustered(int clusters, int per_cluster, uint64_t seed, int bytes = 64) {
  cv::RNG rng(seed);
  cv::Mat centres(clusters, bytes, CV_8U);
  rng.fill(centres, cv::RNG::UNIFORM, 0, 256);
  cv::Mat out(clusters * per_cluster, bytes, CV_8U);
  for (int c = 0; c < clusters; ++c) {
    for (int i = 0; i < per_cluster; ++i) {
      cv::Mat row = out.row(c * per_cluster + i);
      centres.row(c).copyTo(row);
      for (int flip = 0; flip < 12; ++flip) {
        const int bit = rng.uniform(0, bytes * 8);
        row.at<uint8_t>(bit / 8) =
            static_cast<uint8_t>(row.at<uint8_t>(bit / 8) ^ (1 << (bit % 8)));
      }
    }
  }
  return out;
}

Vocabulary Trained() {
  std::vector<cv::Mat> images;
  for (uint64_t i = 0; i < 6; ++i) images.push_back(Clustered(20, 30, 100 + i));
  VocabularyOptions options;
  options.branching = 6;
  options.levels = 3;
  std::string error;
  auto v = Vocabulary::Train(images, options, error);
  EXPECT_TRUE(v) << error;
  return *v;
}

TEST(Vocabulary, SimilarImagesScoreHigherThanOthers) {
  const Vocabulary v = Trained();
  EXPECT_GT(v.words(), 36u);
  const cv::Mat a = Clustered(20, 30, 100);
  const cv::Mat a_again = Clustered(20, 30, 100);  // same scene
  const cv::Mat other = Clustered(20, 30, 105);
  const BowVector wa = v.Transform(a);
  EXPECT_NEAR(Vocabulary::Score(wa, v.Transform(a_again)), 1.0, 1e-6);
  EXPECT_LT(Vocabulary::Score(wa, v.Transform(other)), 0.5);
  double sum = 0;
  for (const auto& [w, x] : wa) sum += static_cast<double>(x);
  EXPECT_NEAR(sum, 1.0, 1e-5);
}

// The inverted index gives every document exactly the pairwise score, and 0 to those with no
// word in common with the query, without visiting them.
TEST(BowIndex, ScoresAsThePairwiseScore) {
  const Vocabulary v = Trained();
  std::vector<BowVector> documents;
  BowIndex index;
  for (uint64_t i = 0; i < 8; ++i) {
    documents.push_back(v.Transform(Clustered(6, 10, 300 + i)));
    EXPECT_EQ(index.Add(documents.back()), i);
  }
  index.Add({});  // a view with no features
  EXPECT_EQ(index.size(), 9u);
  for (uint64_t q = 0; q < 3; ++q) {
    const BowVector query = v.Transform(Clustered(6, 10, 300 + q * 3));
    const std::vector<double> scores = index.Scores(query);
    ASSERT_EQ(scores.size(), 9u);
    for (size_t d = 0; d < documents.size(); ++d) {
      EXPECT_EQ(scores[d], Vocabulary::Score(query, documents[d])) << "document " << d;
    }
    EXPECT_EQ(scores[8], 0.0);
    EXPECT_NEAR(scores[q * 3], 1.0, 1e-6) << "the same scene";
  }
  EXPECT_EQ(index.Scores({}), std::vector<double>(9, 0.0));
  EXPECT_TRUE(BowIndex().Scores(documents[0]).empty());
}

TEST(Vocabulary, SerializesExactly) {
  const Vocabulary v = Trained();
  std::string error;
  const auto back = Vocabulary::Deserialize(v.Serialize(), error);
  ASSERT_TRUE(back) << error;
  const cv::Mat d = Clustered(20, 5, 200);
  for (int r = 0; r < d.rows; ++r)
    EXPECT_EQ(v.Word(d.ptr<uint8_t>(r)), back->Word(d.ptr<uint8_t>(r)));
  EXPECT_EQ(back->Serialize(), v.Serialize());
}

TEST(Vocabulary, RefusesBrokenFilesAndInputs) {
  std::string error;
  EXPECT_FALSE(Vocabulary::Deserialize({1, 2, 3}, error));
  EXPECT_NE(error.find("header"), std::string::npos);
  std::vector<uint8_t> bytes = Trained().Serialize();
  bytes.pop_back();
  EXPECT_FALSE(Vocabulary::Deserialize(bytes, error));
  bytes = Trained().Serialize();
  bytes[24] = 0xff;  // the root's first child pointing far outside the table
  bytes[25] = 0xff;
  EXPECT_FALSE(Vocabulary::Deserialize(bytes, error));
  EXPECT_NE(error.find("outside the tree"), std::string::npos);
  EXPECT_FALSE(Vocabulary::Train({cv::Mat(5, 64, CV_8U, cv::Scalar(1))}, {}, error));
  EXPECT_NE(error.find("too few"), std::string::npos);
  EXPECT_FALSE(Vocabulary::Train({cv::Mat(500, 16, CV_32F)}, {}, error));
  // Descriptors of another length than the vocabulary's give no words.
  EXPECT_TRUE(Trained().Transform(Clustered(2, 5, 1, 32)).empty());
}

}  // namespace
}  // namespace camnav
