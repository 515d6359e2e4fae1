#pragma once
// The MCAP format's records as the writer puts them and the reader takes them (the MCAP
// specification: a magic, then records of an opcode, a length and their fields, little-endian;
// strings and maps length-prefixed).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "recording/little_endian.hpp"

namespace hil::recording::mcap {

inline constexpr char kMagic[] = "\x89MCAP0\r\n";
inline constexpr std::size_t kMagicSize = 8;
enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Little-endian fields appended to a record's content (the spec's serialization).
template <typename Int>
void put(std::string& s, Int v) {
  put_le(s, v);
}
inline void put_string(std::string& s, const std::string& v) {
  put(s, static_cast<std::uint32_t>(v.size()));
  s += v;
}
inline void put_map(std::string& s, const std::vector<std::pair<std::string, std::string>>& m) {
  std::string body;
  for (const auto& [k, v] : m) {
    put_string(body, k);
    put_string(body, v);
  }
  put_string(s, body);
}
inline std::string record_bytes(std::uint8_t op, const std::string& content) {
  std::string r;
  r.push_back(static_cast<char>(op));
  put(r, static_cast<std::uint64_t>(content.size()));
  return r + content;
}

/// A log time: rig seconds in nanoseconds (0 before the start).
inline std::uint64_t nanoseconds(double t_s) {
  if (!(t_s > 0.0)) return 0;
  return static_cast<std::uint64_t>(std::llround(t_s * 1e9));
}

}  // namespace hil::recording::mcap
