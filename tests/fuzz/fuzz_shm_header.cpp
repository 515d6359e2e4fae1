// libFuzzer target: a shared-memory segment with the wire's name holding arbitrary bytes.
// open() must refuse or accept it, and an accepted segment must be readable without undefined
// behaviour: validation of the header and of every index read from it.
#include <sys/mman.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <fcntl.h>
#include <string>

#include "daq/virtual_wire.hpp"

namespace {

// A valid wire segment's bytes, made once by the real code: mutations of it reach the paths
// behind a correct magic and version, which random bytes almost never do.
const std::string& valid_image() {
  static const std::string image = [] {
    using namespace hil;
    const std::string name = "ehs-hil-fuzz-seed-" + std::to_string(getpid());
    daq::ChannelSettings c;
    c.name = "x";
    auto w = daq::VirtualWire::create(name, shm::Side::kPlant, {c}, {c, c, c, c, c}, 1);
    std::string bytes;
    if (w) {
      std::array<double, daq::kMaxChannels> v{};
      for (int i = 0; i < 5; ++i) (void)(*w)->write_outputs(v, i % 2 == 0, i);
      const auto& f = (*w)->segment().header().fields;
      bytes.assign(static_cast<const char*>(static_cast<const void*>(&(*w)->segment().header())),
                   f.total_size);
    }
    return bytes;
  }();
  return image;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hil;
  std::string bytes(reinterpret_cast<const char*>(data), size);
  if (size > 0 && (data[0] & 1) && !valid_image().empty()) {
    // Patch mode: (offset lo, offset hi, value) triples applied to a valid image.
    bytes = valid_image();
    for (std::size_t i = 1; i + 2 < size; i += 3) {
      const std::size_t off = (data[i] | (data[i + 1] << 8)) % bytes.size();
      bytes[off] = static_cast<char>(data[i + 2]);
    }
  }
  // Header fields straight from the bytes.
  shm::HeaderFields h{};
  std::memcpy(&h, bytes.data(), std::min(bytes.size(), sizeof(h)));
  (void)shm::validate_header(h, bytes.size(), daq::wire_layout_info());

  // The same bytes as a real segment, opened and read through the wire.
  const std::string name = "ehs-hil-fuzz-" + std::to_string(getpid());
  const int fd = shm_open(("/" + name).c_str(), O_CREAT | O_RDWR | O_TRUNC, 0600);
  if (fd < 0) return 0;
  if (!bytes.empty() &&
      write(fd, bytes.data(), bytes.size()) != static_cast<ssize_t>(bytes.size())) {
    close(fd);
    shm::Segment::remove(name);
    return 0;
  }
  close(fd);
  daq::ChannelSettings c;
  c.name = "x";
  auto wire = daq::VirtualWire::open(name, shm::Side::kController, {c, c, c, c, c}, {c}, 1);
  if (wire) {
    daq::InputFrame in;
    for (int i = 0; i < 3; ++i) (void)(*wire)->read_inputs(in, 0.0, 0);
    std::array<double, daq::kMaxChannels> v{};
    (void)(*wire)->write_outputs(v, false, 0);
  }
  (void)shm::Segment::create(name, daq::wire_layout_info());  // refuses, or replaces a stale one
  shm::Segment::remove(name);
  return 0;
}
