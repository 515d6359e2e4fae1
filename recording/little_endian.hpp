#pragma once
// Fixed-width integers appended little-endian, as MCAP's records and CDR messages (and the
// Foxglove protocol's binary messages) lay them out.
#include <cstddef>
#include <cstdint>
#include <string>

namespace hil::recording {

template <typename Int>
void put_le(std::string& s, Int v) {
  for (std::size_t i = 0; i < sizeof(Int); ++i) {
    s.push_back(static_cast<char>((static_cast<std::uint64_t>(v) >> (8 * i)) & 0xFF));
  }
}

}  // namespace hil::recording
