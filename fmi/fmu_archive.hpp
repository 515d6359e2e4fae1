#pragma once
// An FMU is a zip archive. These read one entry of it, or unpack all of it into a private
// directory of its own (owner-only) that lives as long as the object. Entry names are checked
// (no absolute paths, no "..": an archive cannot write outside its directory) and sizes capped.
#include <cstddef>
#include <string>

#include "core/expected.hpp"

namespace hil::fmi {

inline constexpr std::size_t kMaxUnpackedBytes = std::size_t{1} << 30;
inline constexpr std::size_t kMaxEntries = 100000;

/// @nonrt The bytes of one entry; an error names the archive and the entry ("not a zip
/// archive", "no modelDescription.xml").
Expected<std::string> read_zip_entry(const std::string& zip_path, const std::string& entry,
                                     std::size_t max_bytes);

/// A directory the archive was unpacked into; removed, with everything in it, on destruction.
class UnpackedArchive {
 public:
  UnpackedArchive() = default;
  explicit UnpackedArchive(std::string dir) : dir_(std::move(dir)) {}
  UnpackedArchive(UnpackedArchive&& o) noexcept : dir_(std::move(o.dir_)) { o.dir_.clear(); }
  UnpackedArchive& operator=(UnpackedArchive&& o) noexcept;
  UnpackedArchive(const UnpackedArchive&) = delete;
  UnpackedArchive& operator=(const UnpackedArchive&) = delete;
  ~UnpackedArchive();
  [[nodiscard]] const std::string& dir() const noexcept { return dir_; }

 private:
  std::string dir_;
};

/// @nonrt Unpacks zip_path into a new directory under $TMPDIR (or /tmp).
Expected<UnpackedArchive> unpack_zip(const std::string& zip_path);

}  // namespace hil::fmi
