// Reading JSON documents with every problem reported at its JSON pointer: shared by the
// loaders of config/ (building files, scenarios).
#pragma once

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "config/problem.h"
#include "core/geometry/camera.h"
#include "core/geometry/polygon.h"

namespace camnav::config {

using nlohmann::json;

std::string FormatNumber(double v);
// JSON pointer (RFC 6901) of `parent` + `key` / `index`.
std::string Child(const std::string& parent, std::string_view key);
std::string Child(const std::string& parent, size_t index);
// "a number", "an object", ... for messages.
const char* TypeName(const json& j);

// Parses `text` after checking its size and nesting depth; on failure appends one problem
// (with line and column where known) and returns null.
std::optional<json> ParseJson(std::string_view text, size_t max_bytes, int max_depth,
                              std::vector<Problem>& errors);

// Reads a whole file into `text`; on failure appends a problem naming the file.
bool ReadTextFile(const std::string& path, size_t max_bytes, std::string& text,
                  std::vector<Problem>& errors);

// Collects problems while reading; every accessor names the path of what it reads.
// JSON pointer (RFC 6901) of `parent` + `key`.

class JsonReader {
 public:
  void Error(const std::string& path, std::string message) {
    errors_.push_back({path, std::move(message)});
  }
  void Warn(const std::string& path, std::string message) {
    warnings_.push_back({path, std::move(message)});
  }
  std::vector<Problem>& errors() { return errors_; }
  std::vector<Problem>& warnings() { return warnings_; }

  // `j` must be an object; warns about fields not in `known`.
  bool Object(const json& j, const std::string& path,
              std::initializer_list<std::string_view> known) {
    if (!j.is_object()) {
      Error(path, std::string("must be an object, not ") + TypeName(j));
      return false;
    }
    for (const auto& [key, value] : j.items()) {
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        Warn(Child(path, key), "unknown field, ignored");
      }
    }
    return true;
  }

  // The member `key` of object `j`, or null with an error when required and missing.
  const json* Member(const json& j, const std::string& path, std::string_view key, bool required) {
    const auto it = j.find(key);
    if (it == j.end()) {
      if (required) Error(Child(path, key), "is required");
      return nullptr;
    }
    return &*it;
  }

  std::optional<std::string> String(const json& j, const std::string& path, std::string_view key,
                                    bool required) {
    const json* v = Member(j, path, key, required);
    if (v == nullptr) return std::nullopt;
    if (!v->is_string()) {
      Error(Child(path, key), std::string("must be a string, not ") + TypeName(*v));
      return std::nullopt;
    }
    return v->get<std::string>();
  }

  // A non-empty identifier without control characters or surrounding white space.
  std::optional<std::string> Id(const json& j, const std::string& path, std::string_view key,
                                bool required) {
    auto s = String(j, path, key, required);
    if (!s) return s;
    const std::string p = Child(path, key);
    if (s->empty()) {
      Error(p, "must not be empty");
      return std::nullopt;
    }
    if (s->size() > 128) {
      Error(p, "must be at most 128 characters");
      return std::nullopt;
    }
    const bool bad_char = std::any_of(s->begin(), s->end(), [](char c) {
      return static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
    });
    if (bad_char || s->front() == ' ' || s->back() == ' ') {
      Error(p, "must not contain control characters or surrounding spaces");
      return std::nullopt;
    }
    return s;
  }

  struct Range {
    std::optional<double> min;       // inclusive
    std::optional<double> min_excl;  // exclusive
    std::optional<double> max;       // inclusive
    std::optional<double> max_excl;  // exclusive
  };
  static Range Positive() { return {std::nullopt, 0.0, std::nullopt, std::nullopt}; }
  static Range NonNegative() { return {0.0, std::nullopt, std::nullopt, std::nullopt}; }
  static Range Between(double lo, double hi) { return {lo, std::nullopt, hi, std::nullopt}; }
  static Range PositiveAtMost(double hi) { return {std::nullopt, 0.0, hi, std::nullopt}; }

  std::optional<double> Number(const json& j, const std::string& path, std::string_view key,
                               bool required, Range range = {}) {
    const json* v = Member(j, path, key, required);
    if (v == nullptr) return std::nullopt;
    return NumberValue(*v, Child(path, key), range);
  }

  std::optional<double> NumberValue(const json& v, const std::string& path, Range range = {}) {
    if (!v.is_number()) {
      Error(path, std::string("must be a number, not ") + TypeName(v));
      return std::nullopt;
    }
    const double x = v.get<double>();
    if (!std::isfinite(x)) {
      Error(path, "must be finite");
      return std::nullopt;
    }
    if (range.min && x < *range.min) {
      Error(path, "must be >= " + FormatNumber(*range.min));
      return std::nullopt;
    }
    if (range.min_excl && x <= *range.min_excl) {
      Error(path, "must be > " + FormatNumber(*range.min_excl));
      return std::nullopt;
    }
    if (range.max && x > *range.max) {
      Error(path, "must be <= " + FormatNumber(*range.max));
      return std::nullopt;
    }
    if (range.max_excl && x >= *range.max_excl) {
      Error(path, "must be < " + FormatNumber(*range.max_excl));
      return std::nullopt;
    }
    return x;
  }

  std::optional<int> Integer(const json& j, const std::string& path, std::string_view key,
                             bool required, int min, int max) {
    const json* v = Member(j, path, key, required);
    if (v == nullptr) return std::nullopt;
    const std::string p = Child(path, key);
    if (!v->is_number_integer() && !(v->is_number_float() && std::isfinite(v->get<double>()) &&
                                     std::floor(v->get<double>()) == v->get<double>())) {
      Error(p, std::string("must be an integer, not ") + TypeName(*v));
      return std::nullopt;
    }
    const double x = v->get<double>();
    if (x < min || x > max) {
      Error(p, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
      return std::nullopt;
    }
    return static_cast<int>(x);
  }

  std::optional<bool> Bool(const json& j, const std::string& path, std::string_view key) {
    const json* v = Member(j, path, key, false);
    if (v == nullptr) return std::nullopt;
    if (!v->is_boolean()) {
      Error(Child(path, key), std::string("must be true or false, not ") + TypeName(*v));
      return std::nullopt;
    }
    return v->get<bool>();
  }

  // A fixed-size array of numbers.
  template <int N>
  std::optional<Eigen::Matrix<double, N, 1>> Vector(const json& v, const std::string& path) {
    if (!v.is_array() || v.size() != static_cast<size_t>(N)) {
      Error(path, "must be an array of " + std::to_string(N) + " numbers");
      return std::nullopt;
    }
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i) {
      const auto x = NumberValue(v[static_cast<size_t>(i)], Child(path, static_cast<size_t>(i)));
      if (!x) return std::nullopt;
      out[i] = *x;
    }
    return out;
  }
  template <int N>
  std::optional<Eigen::Matrix<double, N, 1>> VectorMember(const json& j, const std::string& path,
                                                          std::string_view key, bool required) {
    const json* v = Member(j, path, key, required);
    if (v == nullptr) return std::nullopt;
    return Vector<N>(*v, Child(path, key));
  }

  // An array of at least `min_points` [x, y] points.
  std::optional<std::vector<Eigen::Vector2d>> Points(const json& v, const std::string& path,
                                                     size_t min_points) {
    if (!v.is_array()) {
      Error(path, std::string("must be an array of [x, y] points, not ") + TypeName(v));
      return std::nullopt;
    }
    if (v.size() < min_points) {
      Error(path, "needs at least " + std::to_string(min_points) + " points, has " +
                      std::to_string(v.size()));
      return std::nullopt;
    }
    std::vector<Eigen::Vector2d> out;
    bool ok = true;
    for (size_t i = 0; i < v.size(); ++i) {
      const auto p = Vector<2>(v[i], Child(path, i));
      if (p) {
        out.push_back(*p);
      } else {
        ok = false;
      }
    }
    if (!ok) return std::nullopt;
    return out;
  }

  // Like Points, then checks the ring is a simple polygon (a repeated closing point is dropped).
  std::optional<Polygon2d> SimplePolygon(const json& v, const std::string& path) {
    auto points = Points(v, path, 3);
    if (!points) return std::nullopt;
    if (points->size() > 3 && (points->front() - points->back()).norm() < 1e-12) {
      points->pop_back();
    }
    if (const auto problem = CheckSimplePolygon(*points)) {
      Error(path, "must be a simple polygon: " + *problem);
      return std::nullopt;
    }
    return points;
  }

 private:
  std::vector<Problem> errors_;
  std::vector<Problem> warnings_;
};

// Index of ids of one kind, reporting duplicates.
class IdTable {
 public:
  IdTable(JsonReader& reader, std::string kind) : reader_(reader), kind_(std::move(kind)) {}

  // Registers `id` for the element at `path` (its "id" member); false on a duplicate.
  bool Add(const std::string& id, size_t index, const std::string& path) {
    return Insert(id, index, path);
  }
  // Registers the id of an element that has problems of its own (already reported): references
  // to it resolve to nothing without a second, misleading "unknown" error.
  void AddBroken(const std::string& id, const std::string& path) { Insert(id, std::nullopt, path); }

  // Resolves the reference read from `path`; an error when unknown, nothing (and no error)
  // when it names a broken element.
  std::optional<size_t> Resolve(const std::optional<std::string>& id, const std::string& path) {
    if (!id) return std::nullopt;
    const auto it = ids_.find(*id);
    if (it == ids_.end()) {
      reader_.Error(path, "unknown " + kind_ + " \"" + *id + "\"");
      return std::nullopt;
    }
    return it->second.index;
  }

 private:
  struct Entry {
    std::optional<size_t> index;  // none: the element is broken
    std::string path;
  };
  bool Insert(const std::string& id, std::optional<size_t> index, const std::string& path) {
    const auto [it, inserted] = ids_.emplace(id, Entry{index, path});
    if (!inserted) {
      reader_.Error(Child(path, "id"),
                    "duplicate " + kind_ + " id \"" + id + "\" (also at " + it->second.path + ")");
    }
    return inserted;
  }
  JsonReader& reader_;
  std::string kind_;
  std::map<std::string, Entry> ids_;
};

// The intrinsics object of building-format.md at `path`.
std::optional<Intrinsics> ReadIntrinsics(JsonReader& r, const json& j, const std::string& path);

}  // namespace camnav::config
