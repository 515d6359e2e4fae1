#pragma once
// Set-up calls return Expected<T> instead of throwing; loop calls return a status code.
#include <string>
#include <utility>
#include <variant>

namespace hil {

/// A set-up failure: a message that names the file, key, device or argument at fault.
struct Error {
  std::string message;
  bool transient = false;  ///< worth retrying (e.g. a peer still setting up)
  std::string key;         ///< the configuration key at fault, when there is one
};

/// Value or Error; a minimal stand-in for C++23 std::expected.
template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : data_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Expected(Error error) : data_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  /// True when a value is held.
  [[nodiscard]] bool has_value() const noexcept { return data_.index() == 0; }
  explicit operator bool() const noexcept { return has_value(); }
  /// The value; only valid when has_value().
  T& value() & { return std::get<0>(data_); }
  const T& value() const& { return std::get<0>(data_); }
  T&& value() && { return std::get<0>(std::move(data_)); }
  T* operator->() { return &std::get<0>(data_); }
  const T* operator->() const { return &std::get<0>(data_); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  /// The error; only valid when !has_value().
  [[nodiscard]] const Error& error() const { return std::get<1>(data_); }

 private:
  std::variant<T, Error> data_;
};

/// Expected<void>: success or an Error.
template <>
class [[nodiscard]] Expected<void> {
 public:
  Expected() = default;
  Expected(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT
  [[nodiscard]] bool has_value() const noexcept { return ok_; }
  explicit operator bool() const noexcept { return ok_; }
  [[nodiscard]] const Error& error() const { return error_; }

 private:
  Error error_{};
  bool ok_{true};
};

/// Shorthand for returning an error: `return fail("key 'x': must be > 0");`
inline Error fail(std::string message) { return Error{std::move(message), false, {}}; }
/// An error about one configuration key: "key 'plant.load_mass_kg': must be > 0".
inline Error fail_key(const std::string& key, const std::string& what) {
  return Error{"key '" + key + "': " + what, false, key};
}
/// Shorthand for an error that may clear up by itself.
inline Error fail_transient(std::string message) { return Error{std::move(message), true, {}}; }

}  // namespace hil
