// multipart/form-data bodies (RFC 7578), for uploads from HTML forms and tools such as curl -F.
// Strict and bounded: the parts must be well delimited, and their number and header sizes are
// limited.
#pragma once

#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace camnav::server {

struct FormPart {
  std::string name;          // Content-Disposition's name
  std::string filename;      // its filename, when given
  std::string content_type;  // empty when not given
  std::string_view body;     // into the parsed body
};

// The parts of `body`, given the request's Content-Type (multipart/form-data; boundary=...);
// the problem when it is not a well-formed multipart body. At most 16 parts.
std::variant<std::vector<FormPart>, std::string> ParseMultipart(std::string_view content_type,
                                                                std::string_view body);

}  // namespace camnav::server
