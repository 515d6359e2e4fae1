#include "controller/axis_identifiers.hpp"

#include <algorithm>
#include <cmath>

namespace hil::control {

AxisIdentifiers::AxisIdentifiers(const IdentifierSettings& s, std::vector<AxisWiring> axes)
    : axes_(std::move(axes)), u_(axes_.size(), {0.0, 0.0}) {
  ids_.reserve(axes_.size());
  for (const AxisWiring& a : axes_) {
    IdentifierSettings own = s;  // its own channels' noise; no load force
    for (std::size_t k = 0; k < 4; ++k) own.sensor_noise_rms[k] = a.noise_rms[k];
    own.sensor_noise_rms[4] = 0.0;
    ids_.emplace_back(own);
  }
}

void AxisIdentifiers::learn_later(std::span<const double> sensors, bool valid, double t_s,
                                  bool act_next) noexcept {
  if (axes_.empty()) return;
  pending_.learn = true;
  pending_.valid = valid;
  pending_.t_s = t_s;
  pending_.act_next = act_next;
  pending_.sensor_count = std::min(sensors.size(), pending_.sensors.size());
  std::copy_n(sensors.begin(), pending_.sensor_count, pending_.sensors.begin());
}

void AxisIdentifiers::note_later(std::span<const double> commands, double acts_until_s) noexcept {
  if (axes_.empty()) return;
  pending_.note = true;
  pending_.acts_until_s = acts_until_s;
  pending_.commands.fill(0.0);
  std::copy_n(commands.begin(), std::min(commands.size(), pending_.commands.size()),
              pending_.commands.begin());
}

void AxisIdentifiers::flush() noexcept {
  if (pending_.learn) learn();
  if (pending_.note) note();
  pending_.learn = pending_.note = false;
}

void AxisIdentifiers::learn() noexcept {
  const std::span<const double> frame(pending_.sensors.data(), pending_.sensor_count);
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    const auto& a = axes_[i];
    const auto at = [&](std::size_t k) { return k < frame.size() ? frame[k] : NAN; };
    const Measurement m{at(a.sensors[0]), at(a.sensors[1]), at(a.sensors[2]), at(a.sensors[3]),
                        0.0};
    ids_[i].update(m, pending_.act_next ? u_[i][1] : u_[i][0], pending_.valid && m.finite(),
                   pending_.t_s);
  }
}

void AxisIdentifiers::note() noexcept {
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    const std::size_t c = axes_[i].command;
    const double u = c < pending_.commands.size() ? pending_.commands[c] : 0.0;
    u_[i] = {u, u_[i][0]};
    ids_[i].note_current(pending_.acts_until_s, u);
  }
}

}  // namespace hil::control
