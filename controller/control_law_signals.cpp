// The law's signals by the table's indices (ControlSettings::wiring): its declared reads out
// of the wire's frame, its writes into the command channels, each saturated at its range.
#include <algorithm>
#include <cmath>

#include "controller/control_law.hpp"

namespace hil::control {

bool ControlLaw::gather_reads(const Measurement& m, std::span<const double> sensors) noexcept {
  if (!wiring().resolved) {
    read_[0] = m.position_m;
    read_[1] = m.velocity_m_per_s;
    read_[2] = m.load_pressure_pa;
    read_[3] = m.spool_position_m;
    read_[4] = m.load_force_n;
    read_count_ = kSensorChannels;
    return true;
  }
  read_count_ = wiring().read_count;
  if (sensors.empty()) return false;  // resolved against a table, called without its frame
  bool finite = true;
  for (std::size_t i = 0; i < read_count_; ++i) {
    const std::size_t c = wiring().reads[i];
    read_[i] = c < sensors.size() ? sensors[c] : 0.0;
    finite = finite && std::isfinite(read_[i]);
  }
  return finite;
}

bool ControlLaw::gather_writes(ControlOutput& out) const noexcept {
  const LawWiring& w = wiring();
  const std::size_t n = w.resolved ? w.write_count : 1;
  if (n <= 1) return true;
  const auto all = law_->commands();
  if (all.size() != n) return false;
  for (std::size_t i = 1; i < n; ++i) {
    if (!std::isfinite(all[i])) return false;
    out.commands[w.writes[i]] = std::clamp(all[i], w.range[i].min, w.range[i].max);
  }
  return true;
}

}  // namespace hil::control
