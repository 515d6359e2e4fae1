#include "rig/scope_tap.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <new>
#include <sstream>

namespace hil::rig {

shm::LayoutInfo scope_layout_info() noexcept {
  shm::LayoutInfo l;
  l.layout_id = 0x53434F50;  // "SCOP"
  l.layout_version = 1;
  l.payload_size = sizeof(ScopeLayout);
  l.capacity = kScopeDepth;
  l.frame_size = sizeof(shm::Stamped<ScopeFrame>);
  l.type_sizes = {sizeof(ScopeFrame), sizeof(ScopeRing), sizeof(shm::SegmentHeader), 0, 0, 0, 0, 0};
  return l;
}

std::string scope_segment_name(const std::string& prefix, const std::string& instance,
                               const std::string& role) {
  return shm::segment_name(prefix, instance, "scope-" + role);
}

int remove_stale_taps(const std::string& prefix, const std::string& instance) {
  int removed = 0;
  for (const char* role : {"plant", "controller"}) {
    removed += shm::Segment::remove_if_stale(scope_segment_name(prefix, instance, role)) ? 1 : 0;
  }
  return removed;
}

Expected<std::unique_ptr<ScopeTap>> ScopeTap::create(const std::string& name,
                                                     const std::string& header) {
  auto seg = shm::Segment::create(name, scope_layout_info());
  if (!seg) return seg.error();
  auto* l = new (seg->payload()) ScopeLayout{};
  const std::size_t n = std::min(header.size(), l->columns.size() - 1);
  std::memcpy(l->columns.data(), header.data(), n);
  l->columns[n] = '\0';
  l->column_count = static_cast<std::uint32_t>(std::count(header.begin(), header.end(), ',') + 1);
  seg->mark_ready();
  return std::unique_ptr<ScopeTap>(new ScopeTap(std::move(*seg)));
}

ScopeTap::ScopeTap(shm::Segment seg)
    : seg_(std::move(seg)), writer_(&static_cast<ScopeLayout*>(seg_.payload())->ring) {}

Expected<std::unique_ptr<ScopeReader>> ScopeReader::open(const std::string& name) {
  auto seg = shm::Segment::open(name, scope_layout_info());
  if (!seg) return seg.error();
  const auto* l = static_cast<const ScopeLayout*>(seg->payload());
  // Untrusted: a terminated header of at most kScopeColumns names matching the count.
  std::array<char, sizeof(l->columns)> text{};
  std::memcpy(text.data(), l->columns.data(), text.size());
  if (std::memchr(text.data(), '\0', text.size()) == nullptr) {
    return fail("scope tap " + name + ": column names not terminated");
  }
  std::vector<std::string> columns;
  std::stringstream in(text.data());
  for (std::string c; std::getline(in, c, ',');) columns.push_back(c);
  const std::uint32_t count = l->column_count;
  if (columns.empty() || columns.size() > kScopeColumns || count != columns.size()) {
    return fail("scope tap " + name + ": bad column count " + std::to_string(count));
  }
  for (const auto& c : columns) {
    for (char ch : c) {
      if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_')) {
        return fail("scope tap " + name + ": bad column name");
      }
    }
  }
  return std::unique_ptr<ScopeReader>(new ScopeReader(std::move(*seg), std::move(columns)));
}

ScopeReader::ScopeReader(shm::Segment seg, std::vector<std::string> columns)
    : seg_(std::move(seg)),
      columns_(std::move(columns)),
      reader_(&static_cast<ScopeLayout*>(seg_.payload())->ring) {}

std::size_t ScopeReader::drain(std::vector<std::vector<double>>& rows, std::size_t max) {
  const std::size_t width = columns_.size();
  return reader_.drain(
      [&](const auto& f) {
        if (f.payload.count < width) return;  // a frame that does not fill the row: skip it
        rows.emplace_back(f.payload.value.begin(), f.payload.value.begin() + width);
      },
      max);
}

bool ScopeReader::writer_alive() const noexcept {
  return shm::process_alive(seg_.header().fields.creator_pid);
}

std::uint64_t ScopeReader::dropped() const noexcept {
  return static_cast<const ScopeLayout*>(seg_.payload())->ring.dropped.load();
}

}  // namespace hil::rig
