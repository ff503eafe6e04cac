#include "core/place/vocabulary.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <random>

namespace camnav {
namespace {

constexpr char kMagic[8] = {'C', 'N', 'V', 'O', 'C', 'A', 'B', '1'};

// Bitwise majority of the rows `members` of `data`.
void Median(const std::vector<const uint8_t*>& members, int bytes, uint8_t* out) {
  std::vector<int> ones(static_cast<size_t>(bytes) * 8, 0);
  for (const uint8_t* m : members) {
    for (int bit = 0; bit < bytes * 8; ++bit) {
      ones[static_cast<size_t>(bit)] += (m[bit / 8] >> (bit % 8)) & 1;
    }
  }
  std::memset(out, 0, static_cast<size_t>(bytes));
  for (int bit = 0; bit < bytes * 8; ++bit) {
    if (2 * ones[static_cast<size_t>(bit)] > static_cast<int>(members.size())) {
      out[bit / 8] = static_cast<uint8_t>(out[bit / 8] | (1u << (bit % 8)));
    }
  }
}

template <typename T>
void Put(std::vector<uint8_t>& out, T v) {
  const auto* p = reinterpret_cast<const uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}

template <typename T>
bool Get(const std::vector<uint8_t>& in, size_t& at, T& v) {
  if (at + sizeof(T) > in.size()) return false;
  std::memcpy(&v, in.data() + at, sizeof(T));
  at += sizeof(T);
  return true;
}

}  // namespace

int HammingDistance(const uint8_t* a, const uint8_t* b, int bytes) {
  int d = 0;
  int i = 0;
  for (; i + 8 <= bytes; i += 8) {
    uint64_t x, y;
    std::memcpy(&x, a + i, 8);
    std::memcpy(&y, b + i, 8);
    d += std::popcount(x ^ y);
  }
  for (; i < bytes; ++i) d += std::popcount(static_cast<unsigned>(a[i] ^ b[i]));
  return d;
}

std::optional<std::string> VocabularyOptions::Check() const {
  if (branching < 2 || branching > 64) return "branching must be in [2, 64]";
  if (levels < 1 || levels > 8) return "levels must be in [1, 8]";
  if (std::pow(branching, levels) > 4e6) return "branching^levels must be at most 4 million";
  if (iterations < 1) return "iterations must be >= 1";
  return std::nullopt;
}

std::optional<Vocabulary> Vocabulary::Train(const std::vector<cv::Mat>& images,
                                            const VocabularyOptions& options, std::string& error) {
  if (auto bad = options.Check()) {
    error = *bad;
    return std::nullopt;
  }
  std::vector<const uint8_t*> all;
  int bytes = 0;
  for (const cv::Mat& d : images) {
    if (d.empty()) continue;
    if (d.type() != CV_8U || (bytes != 0 && d.cols != bytes)) {
      error = "descriptors must be binary (CV_8U) and all of one length";
      return std::nullopt;
    }
    bytes = d.cols;
    for (int r = 0; r < d.rows; ++r) all.push_back(d.ptr<uint8_t>(r));
  }
  if (all.size() < static_cast<size_t>(options.branching) * 10) {
    error = "too few descriptors to train on (" + std::to_string(all.size()) + ")";
    return std::nullopt;
  }
  Vocabulary v;
  v.branching_ = options.branching;
  v.levels_ = options.levels;
  v.descriptor_bytes_ = bytes;
  v.nodes_.push_back({});
  v.centres_.assign(static_cast<size_t>(bytes), 0);
  Median(all, bytes, v.centres_.data());
  std::mt19937_64 rng(options.seed);
  // Breadth first: (node, its descriptors, depth).
  struct Job {
    uint32_t node;
    std::vector<const uint8_t*> members;
    int depth;
  };
  std::vector<Job> queue;
  queue.push_back({0, all, 0});
  for (size_t q = 0; q < queue.size(); ++q) {
    Job job = std::move(queue[q]);
    if (job.depth == options.levels || job.members.size() <= static_cast<size_t>(v.branching_)) {
      continue;  // a leaf
    }
    // k-medians++ seeding, then rounds of assignment and bitwise medians.
    const size_t k = static_cast<size_t>(v.branching_);
    std::vector<std::vector<uint8_t>> centres;
    const uint8_t* first = job.members[rng() % job.members.size()];
    centres.emplace_back(first, first + bytes);
    std::vector<double> nearest(job.members.size(), std::numeric_limits<double>::max());
    while (centres.size() < k) {
      double sum = 0;
      for (size_t i = 0; i < job.members.size(); ++i) {
        const double d = HammingDistance(job.members[i], centres.back().data(), bytes);
        nearest[i] = std::min(nearest[i], d * d);
        sum += nearest[i];
      }
      double pick = std::uniform_real_distribution<double>(0, sum)(rng);
      size_t chosen = 0;
      for (; chosen + 1 < job.members.size() && pick > nearest[chosen]; ++chosen) {
        pick -= nearest[chosen];
      }
      centres.emplace_back(job.members[chosen], job.members[chosen] + bytes);
    }
    std::vector<size_t> assignment(job.members.size(), 0);
    for (int it = 0; it < options.iterations; ++it) {
      for (size_t i = 0; i < job.members.size(); ++i) {
        int best = std::numeric_limits<int>::max();
        for (size_t c = 0; c < k; ++c) {
          const int d = HammingDistance(job.members[i], centres[c].data(), bytes);
          if (d < best) {
            best = d;
            assignment[i] = c;
          }
        }
      }
      for (size_t c = 0; c < k; ++c) {
        std::vector<const uint8_t*> in;
        for (size_t i = 0; i < job.members.size(); ++i) {
          if (assignment[i] == c) in.push_back(job.members[i]);
        }
        if (!in.empty()) Median(in, bytes, centres[c].data());
      }
    }
    v.nodes_[job.node].first_child = static_cast<uint32_t>(v.nodes_.size());
    v.nodes_[job.node].children = static_cast<uint32_t>(k);
    for (size_t c = 0; c < k; ++c) {
      const uint32_t child = static_cast<uint32_t>(v.nodes_.size());
      v.nodes_.push_back({});
      v.centres_.insert(v.centres_.end(), centres[c].begin(), centres[c].end());
      std::vector<const uint8_t*> in;
      for (size_t i = 0; i < job.members.size(); ++i) {
        if (assignment[i] == c) in.push_back(job.members[i]);
      }
      queue.push_back({child, std::move(in), job.depth + 1});
    }
  }
  for (uint32_t n = 0; n < v.nodes_.size(); ++n) {
    if (v.nodes_[n].children == 0) {
      v.nodes_[n].word = static_cast<uint32_t>(v.leaves_.size());
      v.leaves_.push_back(n);
    }
  }
  // IDF: log(N / images containing the word).
  std::vector<int> containing(v.leaves_.size(), 0);
  int n_images = 0;
  for (const cv::Mat& d : images) {
    if (d.empty()) continue;
    ++n_images;
    std::vector<uint32_t> seen;
    for (int r = 0; r < d.rows; ++r) seen.push_back(v.Word(d.ptr<uint8_t>(r)));
    std::sort(seen.begin(), seen.end());
    seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
    for (uint32_t w : seen) ++containing[w];
  }
  v.idf_.resize(v.leaves_.size());
  for (size_t w = 0; w < v.leaves_.size(); ++w) {
    v.idf_[w] =
        static_cast<float>(std::log(static_cast<double>(n_images) / std::max(1, containing[w])));
  }
  return v;
}

uint32_t Vocabulary::Word(const uint8_t* descriptor) const {
  uint32_t n = 0;
  while (nodes_[n].children > 0) {
    uint32_t best = nodes_[n].first_child;
    int best_d = std::numeric_limits<int>::max();
    for (uint32_t c = nodes_[n].first_child; c < nodes_[n].first_child + nodes_[n].children; ++c) {
      const int d = HammingDistance(
          descriptor, &centres_[static_cast<size_t>(c) * static_cast<size_t>(descriptor_bytes_)],
          descriptor_bytes_);
      if (d < best_d) {
        best_d = d;
        best = c;
      }
    }
    n = best;
  }
  return nodes_[n].word;
}

BowVector Vocabulary::Transform(const cv::Mat& descriptors) const {
  BowVector out;
  if (descriptors.empty() || descriptors.type() != CV_8U || descriptors.cols != descriptor_bytes_) {
    return out;
  }
  std::map<uint32_t, double> tf;
  for (int r = 0; r < descriptors.rows; ++r) tf[Word(descriptors.ptr<uint8_t>(r))] += 1.0;
  double sum = 0;
  for (auto& [w, x] : tf) {
    x *= static_cast<double>(idf_[w]);
    sum += x;
  }
  if (sum <= 0) return out;
  for (const auto& [w, x] : tf) {
    if (x > 0) out.emplace_back(w, static_cast<float>(x / sum));
  }
  return out;
}

double Vocabulary::Score(const BowVector& a, const BowVector& b) {
  // |a - b|_1 = 2 - sum over common words of (|a_i| + |b_i| - |a_i - b_i|) for L1-normalised
  // vectors (DBoW2's L1 score).
  double common = 0;
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (a[i].first == b[j].first) {
      common +=
          static_cast<double>(a[i].second + b[j].second - std::abs(a[i].second - b[j].second));
      ++i;
      ++j;
    } else if (a[i].first < b[j].first) {
      ++i;
    } else {
      ++j;
    }
  }
  return 0.5 * common;
}

size_t BowIndex::Add(const BowVector& document) {
  const auto id = static_cast<uint32_t>(documents_++);
  for (const auto& [word, weight] : document) {
    if (word >= postings_.size()) postings_.resize(static_cast<size_t>(word) + 1);
    postings_[word].push_back({id, weight});
  }
  return id;
}

std::vector<double> BowIndex::Scores(const BowVector& query) const {
  // Summed word by word in the query's (ascending) order, as Vocabulary::Score sums them.
  std::vector<double> common(documents_, 0.0);
  for (const auto& [word, weight] : query) {
    if (word >= postings_.size()) continue;
    for (const Posting& p : postings_[word]) {
      common[p.document] += static_cast<double>(weight + p.weight - std::abs(weight - p.weight));
    }
  }
  for (double& c : common) c *= 0.5;
  return common;
}

std::vector<uint8_t> Vocabulary::Serialize() const {
  std::vector<uint8_t> out(kMagic, kMagic + 8);
  Put<uint32_t>(out, static_cast<uint32_t>(branching_));
  Put<uint32_t>(out, static_cast<uint32_t>(levels_));
  Put<uint32_t>(out, static_cast<uint32_t>(descriptor_bytes_));
  Put<uint32_t>(out, static_cast<uint32_t>(nodes_.size()));
  for (size_t n = 0; n < nodes_.size(); ++n) {
    Put<uint32_t>(out, nodes_[n].first_child);
    Put<uint32_t>(out, nodes_[n].children);
    Put<float>(out, nodes_[n].children == 0 ? idf_[nodes_[n].word] : 0.0f);
    const size_t at = n * static_cast<size_t>(descriptor_bytes_);
    out.insert(out.end(), centres_.begin() + static_cast<long>(at),
               centres_.begin() + static_cast<long>(at + static_cast<size_t>(descriptor_bytes_)));
  }
  return out;
}

std::optional<Vocabulary> Vocabulary::Deserialize(const std::vector<uint8_t>& in,
                                                  std::string& error) {
  if (in.size() < 24 || std::memcmp(in.data(), kMagic, 8) != 0) {
    error = "not a camnav vocabulary (bad header)";
    return std::nullopt;
  }
  size_t at = 8;
  uint32_t branching = 0, levels = 0, bytes = 0, count = 0;
  Get(in, at, branching);
  Get(in, at, levels);
  Get(in, at, bytes);
  Get(in, at, count);
  if (branching < 2 || branching > 64 || levels < 1 || levels > 8 || bytes < 1 || bytes > 256 ||
      count < 1 || static_cast<uint64_t>(count) * (12 + bytes) != in.size() - at) {
    error = "vocabulary header does not match its size";
    return std::nullopt;
  }
  Vocabulary v;
  v.branching_ = static_cast<int>(branching);
  v.levels_ = static_cast<int>(levels);
  v.descriptor_bytes_ = static_cast<int>(bytes);
  v.nodes_.resize(count);
  v.centres_.resize(static_cast<size_t>(count) * bytes);
  std::vector<float> leaf_idf;
  for (uint32_t n = 0; n < count; ++n) {
    float idf = 0;
    Get(in, at, v.nodes_[n].first_child);
    Get(in, at, v.nodes_[n].children);
    Get(in, at, idf);
    std::memcpy(&v.centres_[static_cast<size_t>(n) * bytes], in.data() + at, bytes);
    at += bytes;
    const Node& node = v.nodes_[n];
    // Children come after their parent and inside the table: no cycles, nothing out of range.
    if (node.children > branching ||
        (node.children > 0 &&
         (node.first_child <= n || node.first_child + node.children > count))) {
      error = "vocabulary node " + std::to_string(n) + " points outside the tree";
      return std::nullopt;
    }
    if (node.children == 0) {
      v.nodes_[n].word = static_cast<uint32_t>(v.leaves_.size());
      v.leaves_.push_back(n);
      leaf_idf.push_back(std::isfinite(idf) ? std::max(0.0f, idf) : 0.0f);
    }
  }
  v.idf_ = std::move(leaf_idf);
  return v;
}

}  // namespace camnav
