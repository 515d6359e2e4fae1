#pragma once
// A small JSON reader for what clients send the scope (the Foxglove protocol's subscribe and
// unsubscribe): untrusted text, so the depth, the sizes and every character are checked and a
// bad document gives nullopt, never an exception or a crash.
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hil::scope {

struct JsonValue {
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject } kind = Kind::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string text;
  std::vector<JsonValue> items;  ///< an array's
  /// An object's members, in order (two vectors: a pair would need JsonValue complete here).
  std::vector<std::string> keys;
  std::vector<JsonValue> values;

  /// An object's member, or nullptr.
  [[nodiscard]] const JsonValue* get(std::string_view key) const;
  /// A number that is an integer within [0, max], or -1.
  [[nodiscard]] long long index(double max) const;
};

/// Parses one JSON document (nesting at most max_depth deep); nullopt if it is not one.
std::optional<JsonValue> parse_json(std::string_view text, int max_depth = 16);

}  // namespace hil::scope
