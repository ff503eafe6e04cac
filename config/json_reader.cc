#include "config/json_reader.h"

#include <filesystem>
#include <fstream>
#include <sstream>

namespace camnav::config {
namespace {

// Deepest nesting of arrays/objects in `text`, scanning outside strings; stops past `limit`.
int NestingDepth(std::string_view text, int limit) {
  int depth = 0;
  int deepest = 0;
  bool in_string = false;
  bool escaped = false;
  for (char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > limit) return deepest;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

std::string LineColumn(std::string_view text, size_t byte) {
  size_t line = 1;
  size_t column = 1;
  for (size_t i = 0; i < std::min(byte, text.size()); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

}  // namespace

std::string Problem::ToString() const { return path.empty() ? message : path + ": " + message; }

std::string FormatNumber(double v) {
  std::ostringstream out;
  out.precision(6);
  out << v;
  return out.str();
}

std::string Child(const std::string& parent, std::string_view key) {
  std::string escaped;
  for (char c : key) {
    if (c == '~') {
      escaped += "~0";
    } else if (c == '/') {
      escaped += "~1";
    } else {
      escaped += c;
    }
  }
  return parent + "/" + escaped;
}

std::string Child(const std::string& parent, size_t index) {
  return parent + "/" + std::to_string(index);
}

const char* TypeName(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::object:
      return "an object";
    case json::value_t::array:
      return "an array";
    case json::value_t::string:
      return "a string";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return "a number";
    default:
      return "an unsupported value";
  }
}

std::optional<json> ParseJson(std::string_view text, size_t max_bytes, int max_depth,
                              std::vector<Problem>& errors) {
  if (text.size() > max_bytes) {
    errors.push_back({"", "the file is " + std::to_string(text.size()) +
                              " bytes, more than the limit of " + std::to_string(max_bytes)});
    return std::nullopt;
  }
  if (NestingDepth(text, max_depth) > max_depth) {
    errors.push_back(
        {"", "arrays and objects are nested deeper than " + std::to_string(max_depth)});
    return std::nullopt;
  }
  try {
    return json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    const std::string what = e.what();
    // nlohmann's message: "[json.exception.parse_error.101] parse error at line 1, column 2: ..."
    const size_t colon = what.find(": ");
    const std::string detail = colon == std::string::npos ? what : what.substr(colon + 2);
    errors.push_back(
        {"", "not valid JSON at " + LineColumn(text, e.byte > 0 ? e.byte - 1 : 0) + ": " + detail});
  } catch (const json::exception& e) {
    // Other parser failures, e.g. a number too large for a double ("number overflow").
    const std::string what = e.what();
    const size_t bracket = what.find("] ");
    errors.push_back({"", "not valid JSON: " +
                              (bracket == std::string::npos ? what : what.substr(bracket + 2))});
  }
  return std::nullopt;
}

bool ReadTextFile(const std::string& path, size_t max_bytes, std::string& text,
                  std::vector<Problem>& errors) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) {
    errors.push_back({"", "cannot read " + path + ": " + ec.message()});
    return false;
  }
  if (size > max_bytes) {
    errors.push_back({"", path + " is " + std::to_string(size) + " bytes, more than the limit of " +
                              std::to_string(max_bytes)});
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  if (!in.good() && !in.eof()) {
    errors.push_back({"", "cannot read " + path});
    return false;
  }
  text = out.str();
  return true;
}

std::optional<Intrinsics> ReadIntrinsics(JsonReader& r, const json& j, const std::string& path) {
  if (!r.Object(j, path, {"width", "height", "fx", "fy", "cx", "cy", "distortion"})) {
    return std::nullopt;
  }
  const auto width = r.Integer(j, path, "width", true, 1, 65535);
  const auto height = r.Integer(j, path, "height", true, 1, 65535);
  const auto fx = r.Number(j, path, "fx", true, JsonReader::Positive());
  const auto fy = r.Number(j, path, "fy", true, JsonReader::Positive());
  const auto cx = r.Number(j, path, "cx", true, JsonReader::NonNegative());
  const auto cy = r.Number(j, path, "cy", true, JsonReader::NonNegative());
  Intrinsics k;
  if (const json* d = r.Member(j, path, "distortion", false)) {
    const std::string dpath = Child(path, "distortion");
    if (!d->is_array() || d->size() < 4 || d->size() > 5) {
      r.Error(dpath, "must be [k1, k2, p1, p2] or [k1, k2, p1, p2, k3]");
      return std::nullopt;
    }
    for (size_t i = 0; i < d->size(); ++i) {
      const auto v = r.NumberValue((*d)[i], Child(dpath, i));
      if (!v) return std::nullopt;
      k.distortion[i] = *v;
    }
  }
  if (!width || !height || !fx || !fy || !cx || !cy) return std::nullopt;
  k.width = *width;
  k.height = *height;
  k.fx = *fx;
  k.fy = *fy;
  k.cx = *cx;
  k.cy = *cy;
  if (*cx > *width) {
    r.Error(Child(path, "cx"), "must be <= width (" + std::to_string(*width) + ")");
    return std::nullopt;
  }
  if (*cy > *height) {
    r.Error(Child(path, "cy"), "must be <= height (" + std::to_string(*height) + ")");
    return std::nullopt;
  }
  return k;
}

}  // namespace camnav::config
