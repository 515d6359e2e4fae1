#pragma once
// Range checks of settings, written once in each settings struct's validate(): the first
// failure names the full configuration key, so that the loader can point at its file and line.
//   return Checks("controller.pid").at_least("kp", kp, 0.0).above("derivative_filter_s", tf, 0.0)
//       .result();
#include <cmath>
#include <optional>
#include <sstream>
#include <string>

#include "core/expected.hpp"

namespace hil {

/// Collects the first failed check of a settings struct. @nonrt
class Checks {
 public:
  /// prefix: the section of the keys, e.g. "controller.pid" ("" for top-level keys).
  explicit Checks(std::string prefix) : prefix_(std::move(prefix)) {}

  /// lo <= v <= hi, finite.
  Checks& range(const std::string& k, double v, double lo, double hi) {
    if (!(std::isfinite(v) && v >= lo && v <= hi)) fail_range(k, v, "[", lo, hi, "]");
    return *this;
  }
  /// lo < v <= hi, finite.
  Checks& range_open_low(const std::string& k, double v, double lo, double hi) {
    if (!(std::isfinite(v) && v > lo && v <= hi)) fail_range(k, v, "(", lo, hi, "]");
    return *this;
  }
  /// v > lo, finite.
  Checks& above(const std::string& k, double v, double lo) {
    if (!(std::isfinite(v) && v > lo)) fail_bound(k, v, "> ", lo);
    return *this;
  }
  /// v >= lo, finite.
  Checks& at_least(const std::string& k, double v, double lo) {
    if (!(std::isfinite(v) && v >= lo)) fail_bound(k, v, ">= ", lo);
    return *this;
  }
  /// Any finite value.
  Checks& finite(const std::string& k, double v) {
    if (!std::isfinite(v)) fail_bound(k, v, "finite", NAN);
    return *this;
  }
  /// A condition with its own message.
  Checks& that(bool ok, const std::string& k, const std::string& what) {
    if (!ok && !error_) error_ = fail_key(key(k), what);
    return *this;
  }
  /// The result of a nested settings struct's validate().
  Checks& nested(const Expected<void>& r) {
    if (!r && !error_) error_ = r.error();
    return *this;
  }
  /// The full key of k in this section.
  [[nodiscard]] std::string key(const std::string& k) const {
    return prefix_.empty() ? k : prefix_ + "." + k;
  }
  /// The first failure, or success.
  [[nodiscard]] Expected<void> result() const {
    if (error_) return *error_;
    return {};
  }

 private:
  void fail_range(const std::string& k, double v, const char* open, double lo, double hi,
                  const char* close) {
    if (error_) return;
    std::ostringstream os;
    os << v << " is out of range " << open << lo << ", " << hi << close;
    error_ = fail_key(key(k), os.str());
  }
  void fail_bound(const std::string& k, double v, const char* what, double bound) {
    if (error_) return;
    std::ostringstream os;
    os << v << " is out of range: must be " << what;
    if (std::isfinite(bound)) os << bound;
    error_ = fail_key(key(k), os.str());
  }
  std::string prefix_;
  std::optional<Error> error_;
};

}  // namespace hil
