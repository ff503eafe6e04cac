// The visual vocabulary file (config/vocabulary/*.voc): Vocabulary::Serialize's bytes.
#pragma once

#include <memory>
#include <string>

#include "core/place/vocabulary.h"

namespace camnav::config {

// The vocabulary shipped with camnav (BRISK, trained by `camnav vocabulary` on real photos).
std::string DefaultVocabularyPath();

// Empty with `error` naming the file and the problem when it cannot be read.
std::shared_ptr<const Vocabulary> LoadVocabularyFile(const std::string& path, std::string& error);
// A --vocabulary option: the file at `path`; the shipped one when empty (none, and no error,
// when it is missing); none for "none". Null with `error` set when a given file cannot be read.
std::shared_ptr<const Vocabulary> LoadVocabularyOption(const std::string& path, std::string& error);

bool SaveVocabularyFile(const Vocabulary& vocabulary, const std::string& path, std::string& error);

}  // namespace camnav::config
