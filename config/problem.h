// A problem found in an input file, located by its JSON pointer.
#pragma once

#include <string>

namespace camnav::config {

struct Problem {
  std::string path;  // JSON pointer, e.g. "/cameras/0/intrinsics/fx"; empty for the whole file
  std::string message;

  std::string ToString() const;  // "/cameras/0/intrinsics/fx: must be > 0"
};

}  // namespace camnav::config
