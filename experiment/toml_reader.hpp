#pragma once
// A checked reader over a toml++ table: each key read is type-checked and marked; whatever is
// left unread is an unknown key. A key that is absent gets the field's current value (the
// settings struct's initializer, its one home) written back, so that the resolved file shows
// every default. Ranges are not checked here but in each settings struct's validate(); check()
// turns such an error into one that names the file and line of the key.
#include <toml++/toml.h>

#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/expected.hpp"

namespace hil::rig {

/// Thrown inside the loader only; load_experiment() turns it into an Error.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// "file:line: " of a node, or "" when it has no source (a default or an override).
std::string location(const toml::node& n);

/// One table being read.
class Section {
 public:
  Section(toml::table& t, std::string path, std::string file)
      : t_(t), path_(std::move(path)), file_(std::move(file)) {}

  /// The full key of k ("controller.pid.kp").
  [[nodiscard]] std::string key_path(const std::string& k) const {
    return path_.empty() ? k : path_ + "." + k;
  }
  /// Throws a ConfigError at k (or this table, or the file).
  [[noreturn]] void error(const std::string& k, const std::string& what) const;
  [[nodiscard]] bool has(const std::string& k) const { return t_.contains(k); }

  // Each get reads k into v if present; else writes v into the table (a default).
  void get(const std::string& k, double& v);
  void get(const std::string& k, int& v);
  void get(const std::string& k, long& v);
  void get(const std::string& k, std::uint64_t& v);
  void get(const std::string& k, bool& v);
  void get(const std::string& k, std::string& v);
  void get(const std::string& k, std::optional<double>& v);
  void get_strings(const std::string& k, std::vector<std::string>& v);
  template <std::size_t N>
  void get(const std::string& k, std::array<double, N>& v) {
    std::vector<double> d(v.begin(), v.end());
    get_numbers(k, d, N);
    for (std::size_t i = 0; i < N; ++i) v[i] = d[i];
  }
  /// An array of exactly count numbers (absent: v, written back).
  void get_numbers(const std::string& k, std::vector<double>& v, std::size_t count);
  /// A string key with a fixed set of spellings, each naming an enum value.
  template <typename E>
  void get_choice(const std::string& k, E& v,
                  std::initializer_list<std::pair<const char*, E>> names) {
    std::string text;
    for (const auto& [n, e] : names) {
      if (e == v) text = n;
    }
    get(k, text);
    std::string list;
    for (const auto& [n, e] : names) {
      if (text == n) {
        v = e;
        return;
      }
      list += (list.empty() ? "" : ", ") + std::string(n);
    }
    error(k, "'" + text + "' is not one of " + list);
  }
  /// Like get, but the key must be present.
  template <typename T>
  void require(const std::string& k, T& v, const char* what = "missing (required)") {
    if (!has(k)) error(k, what);
    get(k, v);
  }
  /// A sub-table (created if missing, so that its defaults appear in the resolved output).
  Section sub(const std::string& k);
  /// An array, or nullptr if absent; expected names what it should hold (for the error).
  toml::array* array(const std::string& k, const std::string& expected);
  /// An array of tables ([[k]]), or nullptr if absent.
  toml::array* array_of_tables(const std::string& k) {
    return array(k, "an array of tables ([[" + key_path(k) + "]])");
  }
  /// Leaves k as it is, read by another process (the plant's leaves the controller's law's
  /// keys to the controller, which checks them).
  void leave(const std::string& k) { (void)mark(k); }
  /// Throws on the first key that was never read.
  void finish() const;
  /// The keys not read so far, in the table's order.
  [[nodiscard]] std::vector<std::string> unread() const;
  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] toml::table& table() { return t_; }

 private:
  toml::node* mark(const std::string& k);
  toml::table& t_;
  std::string path_;
  std::string file_;
  std::set<std::string> used_;
};

/// @nonrt Throws a ConfigError for a failed validate(): at the key's file and line when the
/// error names a key found in root, else at the file.
void check(const Expected<void>& r, const toml::table& root, const std::string& file);

/// @nonrt Parses a TOML file; a syntax error names the file and line.
toml::table parse_file(const std::string& path);
/// @nonrt Moves what dst lacks from src into dst (tables recursively); dst's own keys win.
void fill_missing(toml::table& dst, toml::table& src);
/// @nonrt Applies "section.key=value" (value in TOML syntax; a bare word is a string).
void apply_override(toml::table& root, const std::string& text);

}  // namespace hil::rig
