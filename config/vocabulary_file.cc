#include "config/vocabulary_file.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <vector>

namespace camnav::config {

namespace {
constexpr size_t kMaxVocabularyBytes = 256u << 20;
}

std::string DefaultVocabularyPath() {
#ifdef CAMNAV_VOCABULARY_DIR
  return std::string(CAMNAV_VOCABULARY_DIR) + "/brisk-k10-l4.voc";
#else
  return "config/vocabulary/brisk-k10-l4.voc";
#endif
}

std::shared_ptr<const Vocabulary> LoadVocabularyFile(const std::string& path, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = path + ": cannot read";
    return nullptr;
  }
  in.seekg(0, std::ios::end);
  const auto size = static_cast<size_t>(std::max<std::streamoff>(0, in.tellg()));
  if (size > kMaxVocabularyBytes) {
    error = path + ": larger than " + std::to_string(kMaxVocabularyBytes >> 20) + " MiB";
    return nullptr;
  }
  in.seekg(0);
  std::vector<uint8_t> bytes(size);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  std::string why;
  auto v = Vocabulary::Deserialize(bytes, why);
  if (!v) {
    error = path + ": " + why;
    return nullptr;
  }
  return std::make_shared<const Vocabulary>(std::move(*v));
}

bool SaveVocabularyFile(const Vocabulary& vocabulary, const std::string& path, std::string& error) {
  const std::vector<uint8_t> bytes = vocabulary.Serialize();
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    if (!out) {
      error = tmp + ": cannot write";
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    error = path + ": cannot replace";
    return false;
  }
  return true;
}

std::shared_ptr<const Vocabulary> LoadVocabularyOption(const std::string& path,
                                                       std::string& error) {
  if (path == "none") return nullptr;
  if (!path.empty()) return LoadVocabularyFile(path, error);
  std::string ignored;
  return LoadVocabularyFile(DefaultVocabularyPath(), ignored);
}

}  // namespace camnav::config
