// Camera selection by appearance (DBoW-style): a vocabulary tree over binary descriptors
// (hierarchical k-medians in Hamming space), TF-IDF bag-of-words vectors and the L1 score, so
// that among many cameras those whose POIs look like the phone frame are tried first.
// Pure computation: the vocabulary is read from and written to bytes; files are the caller's.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace camnav {

// Bits that differ between two binary descriptors of `bytes` bytes.
int HammingDistance(const uint8_t* a, const uint8_t* b, int bytes);

// Sparse TF-IDF vector, sorted by word, L1-normalised.
using BowVector = std::vector<std::pair<uint32_t, float>>;

struct VocabularyOptions {
  int branching = 10;  // children per node
  int levels = 4;      // depth: up to branching^levels words
  int iterations = 8;  // k-medians rounds per node
  uint64_t seed = 1;

  std::optional<std::string> Check() const;
};

class Vocabulary {
 public:
  // Trains on the binary descriptors (CV_8U, one row each) of a set of images; the IDF weights
  // come from the same images. Empty with `error` set when the input cannot make a vocabulary.
  static std::optional<Vocabulary> Train(const std::vector<cv::Mat>& descriptors_per_image,
                                         const VocabularyOptions& options, std::string& error);
  static std::optional<Vocabulary> Deserialize(const std::vector<uint8_t>& bytes,
                                               std::string& error);
  std::vector<uint8_t> Serialize() const;

  size_t words() const { return leaves_.size(); }
  int descriptor_bytes() const { return descriptor_bytes_; }
  int branching() const { return branching_; }
  int levels() const { return levels_; }

  // The word of one descriptor (a row of `descriptor_bytes()` bytes).
  uint32_t Word(const uint8_t* descriptor) const;
  // TF-IDF of a set of descriptors; empty when they are not this vocabulary's kind.
  BowVector Transform(const cv::Mat& descriptors) const;
  // 1 - |a - b|_1 / 2: 1 for the same distribution of words, 0 for none in common.
  static double Score(const BowVector& a, const BowVector& b);

 private:
  struct Node {
    uint32_t first_child = 0;  // index of the first child; 0: a leaf
    uint32_t children = 0;
    uint32_t word = 0;  // leaves
  };
  int branching_ = 0;
  int levels_ = 0;
  int descriptor_bytes_ = 0;
  std::vector<Node> nodes_;       // nodes_[0] is the root; children are contiguous
  std::vector<uint8_t> centres_;  // descriptor_bytes_ per node
  std::vector<uint32_t> leaves_;  // node of each word
  std::vector<float> idf_;        // per word
};

// An inverted index of bags of words (DBoW's database): for each word, the documents that hold it
// and their weights. A query visits only the documents that share a word with it, and scores
// each exactly as Vocabulary::Score (the L1 score needs only the common words).
class BowIndex {
 public:
  // Adds a document (an L1-normalised bag of words, as Vocabulary::Transform gives); its id is
  // the number of documents added before it.
  size_t Add(const BowVector& document);
  size_t size() const { return documents_; }
  // Every document's score against `query`, by id; 0 for those with no word in common.
  std::vector<double> Scores(const BowVector& query) const;

 private:
  struct Posting {
    uint32_t document = 0;
    float weight = 0;
  };
  std::vector<std::vector<Posting>> postings_;  // by word
  size_t documents_ = 0;
};

}  // namespace camnav
