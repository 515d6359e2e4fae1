// libFuzzer: the readers of untrusted bytes a user brings to replay and a client sends the
// scope: an MCAP file (any bytes after the magic) and the Foxglove protocol's JSON. Neither
// may crash, hang or read out of bounds; errors are values.
#include <cstddef>
#include <cstdint>
#include <string>

#include "recording/recording_reader.hpp"
#include "scope/json_value.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  (void)hil::recording::parse_mcap("\x89MCAP0\r\n" + bytes, "fuzz.mcap");
  (void)hil::recording::parse_mcap(bytes, "fuzz.mcap");
  (void)hil::scope::parse_json(bytes);
  return 0;
}
