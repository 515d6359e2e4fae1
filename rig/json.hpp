#pragma once
// A small JSON writer for the run summary and the scope server (non-real-time only).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace hil::rig {

/// Builds one JSON document; keys are written in the order given.
class Json {
 public:
  Json& begin_object(const char* key = nullptr) { return open(key, '{'); }
  Json& end_object() { return close('}'); }
  Json& begin_array(const char* key = nullptr) { return open(key, '['); }
  Json& end_array() { return close(']'); }
  Json& value(const char* key, double v) {
    prefix(key);
    if (std::isfinite(v)) {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%.10g", v);
      out_ += buf;
    } else {
      out_ += "null";
    }
    return *this;
  }
  Json& value(const char* key, long long v) {
    prefix(key);
    out_ += std::to_string(v);
    return *this;
  }
  Json& value(const char* key, unsigned long long v) {
    prefix(key);
    out_ += std::to_string(v);
    return *this;
  }
  Json& value(const char* key, int v) { return value(key, static_cast<long long>(v)); }
  Json& value(const char* key, unsigned long v) {
    return value(key, static_cast<unsigned long long>(v));
  }
  Json& value(const char* key, bool v) {
    prefix(key);
    out_ += v ? "true" : "false";
    return *this;
  }
  Json& value(const char* key, const std::string& v) {
    prefix(key);
    out_ += '"';
    for (char c : v) {
      if (c == '"' || c == '\\') {
        out_ += '\\';
        out_ += c;
      } else if (static_cast<unsigned char>(c) < 0x20) {
        char buf[8];
        std::snprintf(buf, sizeof(buf), "\\u%04x", c);
        out_ += buf;
      } else {
        out_ += c;
      }
    }
    out_ += '"';
    return *this;
  }
  Json& value(const char* key, const char* v) { return value(key, std::string(v)); }
  /// A JSON document written elsewhere (an answer already checked to be JSON), as it is.
  Json& raw(const char* key, const std::string& json) {
    prefix(key);
    out_ += json;
    return *this;
  }
  Json& null(const char* key) { return raw(key, "null"); }
  [[nodiscard]] const std::string& str() const { return out_; }

 private:
  Json& open(const char* key, char c) {
    prefix(key);
    out_ += c;
    first_.push_back(true);
    return *this;
  }
  Json& close(char c) {
    first_.pop_back();
    out_ += c;
    return *this;
  }
  void prefix(const char* key) {
    if (!first_.empty()) {
      if (!first_.back()) out_ += ',';
      first_.back() = false;
    }
    if (key != nullptr) {
      out_ += '"';
      out_ += key;
      out_ += "\":";
    }
  }
  std::string out_;
  std::vector<bool> first_;
};

}  // namespace hil::rig
