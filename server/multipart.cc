#include "server/multipart.h"

#include <algorithm>
#include <cctype>

namespace camnav::server {
namespace {

constexpr size_t kMaxParts = 16;
constexpr size_t kMaxPartHeaderBytes = 8 * 1024;

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// The value of parameter `key` in a header value such as `form-data; name="image"`.
std::string Param(std::string_view value, std::string_view key) {
  size_t at = 0;
  while ((at = value.find(';', at)) != std::string_view::npos) {
    ++at;
    std::string_view rest = Trim(value.substr(at));
    const size_t eq = rest.find('=');
    if (eq == std::string_view::npos) continue;
    if (Lower(Trim(rest.substr(0, eq))) != key) continue;
    std::string_view v = Trim(rest.substr(eq + 1));
    if (!v.empty() && v.front() == '"') {
      const size_t close = v.find('"', 1);
      return std::string(v.substr(1, close == std::string_view::npos ? v.npos : close - 1));
    }
    return std::string(v.substr(0, v.find(';')));
  }
  return {};
}

}  // namespace

std::variant<std::vector<FormPart>, std::string> ParseMultipart(std::string_view content_type,
                                                                std::string_view body) {
  if (Lower(Trim(content_type.substr(0, content_type.find(';')))) != "multipart/form-data") {
    return std::string("not multipart/form-data");
  }
  const std::string boundary = Param(content_type, "boundary");
  if (boundary.empty() || boundary.size() > 70) {
    return std::string("multipart/form-data needs a boundary of 1-70 characters");
  }
  const std::string delimiter = "--" + boundary;
  if (body.substr(0, delimiter.size()) != delimiter) {
    return std::string("the body does not start with the boundary");
  }
  std::vector<FormPart> parts;
  size_t at = delimiter.size();
  for (;;) {
    if (body.substr(at, 2) == "--") return parts;  // the closing delimiter
    if (body.substr(at, 2) != "\r\n") return std::string("a boundary line is not followed by CRLF");
    at += 2;
    if (parts.size() == kMaxParts) {
      return "more than " + std::to_string(kMaxParts) + " parts";
    }
    const size_t headers_end = body.find("\r\n\r\n", at);
    if (headers_end == std::string_view::npos || headers_end - at > kMaxPartHeaderBytes) {
      return "part " + std::to_string(parts.size() + 1) + ": its headers do not end";
    }
    FormPart part;
    std::string_view headers = body.substr(at, headers_end - at);
    while (!headers.empty()) {
      const size_t eol = headers.find("\r\n");
      const std::string_view line = headers.substr(0, eol);
      headers = eol == std::string_view::npos ? std::string_view() : headers.substr(eol + 2);
      const size_t colon = line.find(':');
      if (colon == std::string_view::npos) continue;
      const std::string key = Lower(Trim(line.substr(0, colon)));
      const std::string_view value = Trim(line.substr(colon + 1));
      if (key == "content-disposition") {
        if (Lower(value.substr(0, value.find(';'))) != "form-data") {
          return "part " + std::to_string(parts.size() + 1) + " is not form-data";
        }
        part.name = Param(value, "name");
        part.filename = Param(value, "filename");
      } else if (key == "content-type") {
        part.content_type = std::string(value);
      }
    }
    if (part.name.empty()) {
      return "part " + std::to_string(parts.size() + 1) + " has no name";
    }
    const size_t start = headers_end + 4;
    const size_t end = body.find("\r\n" + delimiter, start);
    if (end == std::string_view::npos) {
      return "part \"" + part.name + "\" does not end with the boundary";
    }
    part.body = body.substr(start, end - start);
    parts.push_back(std::move(part));
    at = end + 2 + delimiter.size();
  }
}

}  // namespace camnav::server
