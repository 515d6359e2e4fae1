#pragma once
// In-process lock-step composition of the real parts - plant simulator, the wire's DAC and ADC
// models, the control law - sample by sample, as the two processes run in lock-step mode but
// without shared memory, for fast accuracy checks of the algorithms.
#include <array>
#include <cmath>
#include <vector>

#include "controller/control_law.hpp"
#include "daq/adc_model.hpp"
#include "daq/analog_io.hpp"
#include "plant_sim/plant_simulator.hpp"

namespace hil::testing {

/// The default channels of config/experiments (ranges chosen not to clip the paper's runs).
inline std::vector<daq::ChannelSettings> default_sensors(double noise_lsb = 1.0) {
  struct Spec {
    const char* name;
    const char* unit;
    double span;
  };
  static constexpr Spec kSpecs[] = {{"position", "m", 0.25},
                                    {"velocity", "m/s", 2.0},
                                    {"load_pressure", "Pa", 5e7},
                                    {"spool_position", "m", 3e-4},
                                    {"load_force", "N", 5000.0}};
  std::vector<daq::ChannelSettings> out(std::size(kSpecs));
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].name = std::string(kSpecs[i].name);
    out[i].unit = std::string(kSpecs[i].unit);
    out[i].eng_min = -kSpecs[i].span;
    out[i].eng_max = kSpecs[i].span;
    out[i].noise_lsb = noise_lsb;
  }
  return out;
}
inline daq::ChannelSettings default_valve_channel(double noise_lsb = 1.0) {
  daq::ChannelSettings c;
  c.name = "valve_current";
  c.unit = "mA";
  c.eng_min = -12.0;
  c.eng_max = 12.0;
  c.noise_lsb = noise_lsb;
  return c;
}

/// The two-tone excitation of identification_two_tone: 4 sin(2 pi t) + 3 sin(10 pi t) mA.
inline control::Signal two_tone() {
  control::Signal s;
  s.kind = control::SignalKind::kMultiSine;
  s.tone_count = 2;
  s.tones[0] = {4.0, 1.0, 0.0};
  s.tones[1] = {3.0, 5.0, 0.0};
  return s;
}

/// Per-sample record of a run.
struct Sample {
  double t, x1_true, x_d, u;
  Theta theta;
  control::Phase phase;
};

/// Runs plant and law for n samples of dt; returns the trace. delayed: the plant applies each
/// command from its next sample, as across the rig's wire (the law's LoopTiming should say so);
/// otherwise at once. phase: the controller samples this fraction of a period after the plant
/// (its time, and the reference's, is phase dt ahead of the sample it reads).
inline std::vector<Sample> run_closed_loop(plant::PlantSimulator& plant, control::ControlLaw& law,
                                           long n, double dt, std::uint64_t seed,
                                           double noise_lsb = 1.0, bool delayed = false,
                                           double phase = 0.0) {
  const auto sensors = default_sensors(noise_lsb);
  std::vector<daq::AdcModel> adc;
  std::vector<daq::ChannelScale> dac;
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    adc.emplace_back(sensors[i], seed * 31 + i);
    dac.emplace_back(sensors[i]);
  }
  const auto valve = default_valve_channel(noise_lsb);
  daq::AdcModel valve_adc(valve, seed * 31 + 17);
  daq::ChannelScale valve_dac(valve);
  std::array<bool, control::kSensorChannels> noisy{};
  noisy.fill(noise_lsb > 0.0);
  control::SensorGuard guard(control::SensorGuardSettings{}, noisy);
  std::vector<Sample> trace;
  trace.reserve(static_cast<std::size_t>(n));
  double held_ma = 0.0;  // the command on the wire at the plant's sample instant
  for (long k = 0; k < n; ++k) {
    const double t = k * dt;
    const auto& x = plant.state();
    const std::array<double, 5> truth = {x[0], x[1], x[2], x[3], plant.load_force_n()};
    std::array<double, 5> meas{};
    control::SensorSample sample;
    for (std::size_t i = 0; i < 5; ++i) {
      const auto s = adc[i].sample(daq::dac_output(dac[i], truth[i]), true, t);
      meas[i] = s.value;
      sample.channel[i] = {s.code, (s.flags & daq::kSaturated) != 0,
                           (s.flags & daq::kNotANumber) != 0, (s.flags & daq::kDropped) != 0};
    }
    const control::Measurement m{meas[0], meas[1], meas[2], meas[3], meas[4]};
    auto out = law.update(t + phase * dt, m, guard.assess(sample));
    law.finish(out);
    trace.push_back({t, x[0], out.reference[0], out.u_ma, out.theta, out.phase});
    const double u_plant =
        valve_adc.sample(daq::dac_output(valve_dac, delayed ? held_ma : out.u_ma), true, t).value;
    held_ma = out.u_ma;
    plant.step(u_plant);
  }
  return trace;
}

}  // namespace hil::testing
