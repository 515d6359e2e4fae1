#pragma once
// One CSV row built in a fixed buffer with std::to_chars, then written with one fwrite. Every
// double is written as the shortest decimal that reads back to the same double (to_chars'
// shortest form): the file is the loop's values bit for bit, so that figures computed from it
// and from the record in memory (a sweep's cases) are the same. The digits a field list names
// are its values' meaningful digits, for the reader; they cut none.
#include <array>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <string>

namespace hil::rig {

// A row is written by one field list (a template over the row type) that names each field:
// CsvRow and the scope's ValueRow ignore the names, HeaderRow keeps only them, so that a
// file's header comes from the same list as its rows.
class CsvRow {
 public:
  /// A double in scientific notation's field (digits: its meaningful ones), round-trip exact.
  CsvRow& sci(const char* /*name*/, double v, int /*digits*/) noexcept { return shortest(v); }
  /// A double in fixed notation's field, round-trip exact.
  CsvRow& fixed(const char* /*name*/, double v, int /*digits*/) noexcept { return shortest(v); }
  /// %d, %u, %llu
  template <typename Int>
  CsvRow& integer(const char* /*name*/, Int v) noexcept {
    return put([&](char* b, char* e) { return std::to_chars(b, e, v); });
  }
  /// Ends the row and writes it; the builder is empty again.
  void write(std::FILE* f) noexcept {
    buf_[n_++] = '\n';
    std::fwrite(buf_.data(), 1, n_, f);
    n_ = 0;
  }

 private:
  CsvRow& shortest(double v) noexcept {
    return put([&](char* b, char* e) { return std::to_chars(b, e, v); });
  }
  // A field never exceeds kField characters; a row that would overflow the buffer is cut
  // (never written past its end) - rows here are a few hundred characters.
  static constexpr std::size_t kField = 48;
  template <typename Conv>
  CsvRow& put(Conv&& conv) noexcept {
    if (n_ + kField + 2 > buf_.size()) return *this;
    if (n_ > 0) buf_[n_++] = ',';
    const auto r = conv(buf_.data() + n_, buf_.data() + n_ + kField);
    if (r.ec == std::errc()) n_ = static_cast<std::size_t>(r.ptr - buf_.data());
    return *this;
  }
  std::array<char, 2048> buf_{};
  std::size_t n_ = 0;
};

/// The names of a field list, comma-separated: a CSV file's header.
class HeaderRow {
 public:
  HeaderRow& sci(const char* name, double, int) { return put(name); }
  HeaderRow& fixed(const char* name, double, int) { return put(name); }
  template <typename Int>
  HeaderRow& integer(const char* name, Int) {
    return put(name);
  }
  [[nodiscard]] const std::string& text() const noexcept { return text_; }

 private:
  HeaderRow& put(const char* name) {
    if (!text_.empty()) text_ += ',';
    text_ += name;
    return *this;
  }
  std::string text_;
};

}  // namespace hil::rig
