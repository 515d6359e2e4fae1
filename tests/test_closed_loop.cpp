// Accuracy of the algorithms against the plant, in deterministic lock-step (in process, the
// real plant, DAC/ADC models and control law sample by sample; 16-bit, 1 LSB rms noise, 1 ms).
// The acceptance figures of the algorithms; the two-process lock-step runs are in
// tests/integration/test_rig_runs.py.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tests/closed_loop.hpp"

using namespace hil;
using namespace hil::control;
using namespace hil::testing;

namespace {

constexpr double kDt = 1e-3;

Theta off_by(double fraction) {  // +-fraction alternately, as a poor prior
  Theta t = kTable2SetValues;
  for (int i = 0; i < kThetaCount; ++i) t[i] *= (i % 2 ? 1.0 + fraction : 1.0 - fraction);
  return t;
}

Signal sine(double amplitude, double hz) {
  Signal s;
  s.kind = SignalKind::kMultiSine;
  s.tone_count = 1;
  s.tones[0] = {amplitude, hz, 0.0};
  return s;
}

struct Run {
  std::vector<Sample> trace;
  Theta truth;
};

Run identify(const Signal& excitation, double load_amplitude_n, DerivativeMethod method,
             double forgetting = 1.0, std::vector<plant::ParameterChange> changes = {},
             long samples = 20000) {
  plant::LoadProfile load;
  load.amplitude_n = load_amplitude_n;
  load.frequency_hz = 0.5;  // the paper's 1000 sin(pi t)
  auto p = *plant::PlantSimulator::create(plant::CylinderSettings{}, {}, load, changes, kDt, 1);
  ControlSettings s;
  s.mode = ControlMode::kIdentify;
  s.identification.theta_initial = off_by(0.3);
  s.identification.method = method;
  s.identification.rls.forgetting = forgetting;
  s.excitation = excitation;
  auto law = *ControlLaw::create(s);
  auto trace = run_closed_loop(p, law, samples, kDt, 42);
  return {std::move(trace), p.theta_true()};
}

double rel(double est, double truth) { return est / truth - 1.0; }

void expect_paper_accuracy(const Run& r) {
  const Theta& e = r.trace.back().theta;
  const Theta& t = r.truth;
  for (int i : {kT21, kT23, kT24, kT41, kT42}) {
    EXPECT_LE(std::abs(rel(e[i], t[i])), 0.005) << kThetaNames[i] << " " << rel(e[i], t[i]);
  }
  EXPECT_LE(std::abs(rel(e[kT22], t[kT22])), 0.02) << rel(e[kT22], t[kT22]);
  EXPECT_LE(std::abs(rel(e[kT31] / e[kT33], t[kT31] / t[kT33])), 0.005);
  EXPECT_LE(std::abs(rel(e[kT32] / e[kT33], t[kT32] / t[kT33])), 0.005);
}

struct Tracking {
  double peak, steady_max, steady_rms;
};
// phase: the controller's instants lie this fraction of a period after the plant's samples;
// x1 is interpolated there.
Tracking tracking(const std::vector<Sample>& tr, double from_s, double to_s = 1e9,
                  double phase = 0.0) {
  Tracking out{0, 0, 0};
  double sum = 0;
  long n = 0;
  for (std::size_t i = 0; i + 1 < tr.size(); ++i) {
    const auto& s = tr[i];
    const double x1 = (1.0 - phase) * s.x1_true + phase * tr[i + 1].x1_true;
    const double e = std::abs(s.x_d - x1);
    out.peak = std::max(out.peak, e);
    if (s.t >= from_s && s.t < to_s) {
      out.steady_max = std::max(out.steady_max, e);
      sum += e * e;
      ++n;
    }
  }
  out.steady_rms = std::sqrt(sum / std::max(1L, n));
  return out;
}

Tracking track(ControlMode mode, const BacksteppingGains& k, const Theta& theta0,
               bool delayed = false, bool compensate = true, double phase = 0.0) {
  auto p = *plant::PlantSimulator::create(plant::CylinderSettings{}, {}, plant::LoadProfile{}, {},
                                          kDt, 1);
  p.set_state(p.model().held_equilibrium(0.0, 1000.0, nullptr));  // at rest on x_d(0) = 0
  ControlSettings s;
  s.mode = mode;
  std::copy(k.begin(), k.end(), s.law_values[slot_of(ControlMode::kBackstepping)].begin());
  s.identification.theta_initial = theta0;
  s.reference = sine(0.05, 0.5);  // x_d = 0.05 sin(pi t)
  s.probe = two_tone();
  s.probe.tones[0].amplitude = 2.0;
  s.probe.tones[1].amplitude = 1.5;
  if (delayed) {  // the rig's timing: the command acts from the plant's next sample
    s.timing.apply_after_s = kDt;
    s.timing.sample_age_s = phase * kDt;
    s.timing.compensate = compensate;
  }
  auto law = *ControlLaw::create(s);
  const auto tr = run_closed_loop(p, law, 20000, kDt, 42, 1.0, delayed, phase);
  return mode == ControlMode::kAdaptive ? tracking(tr, 10.0, 1e9, phase)
                                        : tracking(tr, 4.0, 1e9, phase);
}

constexpr BacksteppingGains kTable4{80, 80, 160, 160};
constexpr BacksteppingGains kTable5{160, 160, 320, 320};

}  // namespace

TEST(Identification, PaperInputConstantLoad) {
  const auto r = identify(sine(10.0, 1.0), 0.0, DerivativeMethod::kStateVariableFilter);
  expect_paper_accuracy(r);
}

TEST(Identification, PaperInputVaryingLoad) {
  const auto r = identify(sine(10.0, 1.0), 1000.0, DerivativeMethod::kStateVariableFilter);
  expect_paper_accuracy(r);
}

TEST(Identification, TwoToneRecoversRowThreeAbsolutely) {
  const auto r = identify(two_tone(), 0.0, DerivativeMethod::kStateVariableFilter);
  const Theta& e = r.trace.back().theta;
  for (int i : {kT31, kT32, kT33}) {
    EXPECT_LE(std::abs(rel(e[i], r.truth[i])), 0.03)
        << kThetaNames[i] << " " << rel(e[i], r.truth[i]);
  }
  // The single tone leaves the common scale of row 3 unidentified (collinear columns).
  const auto single = identify(sine(10.0, 1.0), 0.0, DerivativeMethod::kStateVariableFilter);
  EXPECT_GT(std::abs(rel(single.trace.back().theta[kT31], single.truth[kT31])), 0.05);
}

TEST(Identification, BackwardDifferenceReproducesThePapersBias) {
  const auto r = identify(sine(10.0, 1.0), 0.0, DerivativeMethod::kBackwardDifference);
  const double b22 = rel(r.trace.back().theta[kT22], r.truth[kT22]);
  EXPECT_LT(b22, -0.10) << b22;  // paper: -15 %
  EXPECT_GT(b22, -0.30) << b22;
}

TEST(Identification, ForgettingTracksABulkModulusDrop) {
  const auto r = identify(two_tone(), 0.0, DerivativeMethod::kStateVariableFilter, 0.999,
                          {{10.0, "bulk_modulus_pa", 0.8}}, 21000);
  double settled_at = -1.0;
  for (const auto& s : r.trace) {
    if (s.t < 10.0) continue;
    bool ok = true;
    for (int i : {kT31, kT32, kT33}) ok = ok && std::abs(rel(s.theta[i], r.truth[i])) <= 0.05;
    if (ok && settled_at < 0) settled_at = s.t;
    if (!ok) settled_at = -1.0;
  }
  ASSERT_GT(settled_at, 0.0) << "row 3 never settled within 5 % of the new values";
  EXPECT_LE(settled_at - 10.0, 10.0);
  RecordProperty("seconds_to_track_bulk_modulus_change", std::to_string(settled_at - 10.0));
}

TEST(Tracking, BacksteppingTable5WithIdentifiedTheta) {
  const auto id = identify(two_tone(), 0.0, DerivativeMethod::kStateVariableFilter);
  const Tracking t = track(ControlMode::kBackstepping, kTable5, id.trace.back().theta);
  EXPECT_LE(t.steady_max, 0.02e-3) << t.steady_max;
  EXPECT_LE(t.steady_rms, 0.01e-3) << t.steady_rms;
  EXPECT_LE(t.peak, 1.5e-3) << t.peak;
  RecordProperty("steady_max_um", std::to_string(t.steady_max * 1e6));
}

TEST(Tracking, BacksteppingTable4WithIdentifiedTheta) {
  const auto id = identify(two_tone(), 0.0, DerivativeMethod::kStateVariableFilter);
  const Tracking t = track(ControlMode::kBackstepping, kTable4, id.trace.back().theta);
  EXPECT_LE(t.steady_max, 0.05e-3) << t.steady_max;
}

TEST(Tracking, PidTable3IsInTheMillimetreClass) {
  const Tracking t = track(ControlMode::kPid, kTable5, kTable2SetValues);
  RecordProperty("pid_steady_max_mm", std::to_string(t.steady_max * 1e3));
  // Measured 1.97 mm (seed 42): far behind backstepping, as in the paper; bounds 1.5-2.5 mm.
  EXPECT_GT(t.steady_max, 1.5e-3) << t.steady_max;
  EXPECT_LT(t.steady_max, 2.5e-3) << t.steady_max;
}

TEST(Tracking, AdaptiveFromThirtyPercentOffReachesTable5AccuracyWithinTenSeconds) {
  const Tracking t = track(ControlMode::kAdaptive, kTable5, off_by(0.3));
  EXPECT_LE(t.steady_max, 0.02e-3) << t.steady_max;
  EXPECT_LE(t.steady_rms, 0.01e-3) << t.steady_rms;
}

// The plant's five sensors through the 16-bit ADC model (1 LSB of noise), as the rig reads them.
class Sensors {
 public:
  Sensors() : channels_(default_sensors(1.0)) {
    for (std::size_t i = 0; i < channels_.size(); ++i) adc_.emplace_back(channels_[i], 42 * 31 + i);
  }
  Measurement read(const plant::PlantSimulator& p, double t_s) {
    const auto& x = p.state();
    const std::array<double, 5> truth = {x[0], x[1], x[2], x[3], p.load_force_n()};
    std::array<double, 5> v{};
    for (std::size_t i = 0; i < 5; ++i) {
      v[i] = adc_[i]
                 .sample(daq::dac_output(daq::ChannelScale(channels_[i]), truth[i]), true, t_s)
                 .value;
    }
    return {v[0], v[1], v[2], v[3], v[4]};
  }

 private:
  std::vector<daq::ChannelSettings> channels_;
  std::vector<daq::AdcModel> adc_;
};

TEST(Identification, MissedSamplesWithoutSampleNumbers) {
  // On two free clocks a read now and then finds the same plant sample again (the loop holds
  // it: the heartbeat did not toggle) or misses one; the identifier knows no sample numbers,
  // only its own instants, so a missed sample is a gap of two periods it bridges. Here one in
  // 997 is missed, ten times what 100 ppm of drift does. The sensors go through the 16-bit
  // ADC model with 1 LSB of noise, as in the other closed-loop tests.
  auto p = *plant::PlantSimulator::create(plant::CylinderSettings{}, {}, plant::LoadProfile{}, {},
                                          kDt, 1);
  IdentifierSettings s;
  s.theta_initial = off_by(0.3);
  ThetaIdentifier id(s);
  const Signal u = two_tone();
  Sensors sensors;
  double u_prev = 0.0;
  for (std::uint64_t k = 1; k <= 20000; ++k) {
    const Measurement m = sensors.read(p, static_cast<double>(k) * kDt);
    if (k % 997 != 0) id.update(m, u_prev, true, static_cast<double>(k) * kDt);
    u_prev = u.evaluate(static_cast<double>(k) * kDt)[0];
    id.note_current(static_cast<double>(k + 1) * kDt, u_prev);  // acts over [t_k, t_k+1)
    p.step(u_prev);
  }
  const Theta& e = id.theta();
  for (int i : {kT21, kT23, kT24, kT41, kT42}) {
    EXPECT_LE(std::abs(rel(e[i], p.theta_true()[i])), 0.005)
        << kThetaNames[i] << " " << rel(e[i], p.theta_true()[i]);
  }
  EXPECT_LE(std::abs(rel(e[kT31] / e[kT33], p.theta_true()[kT31] / p.theta_true()[kT33])), 0.005);
}

// The identification experiment's input (10 mA at 1 Hz) through the ADC model, with a stall
// of the controller every stall_every samples: for gap_samples plant samples it writes
// nothing, so the plant holds the last command. With `gaps` it reads nothing either, and the
// identifier sees each gap only as the time between its instants; without, it sees every
// sample of the same run (the reference).
Theta identify_through_stalls(long stall_every, int gap_samples, bool gaps) {
  auto p = *plant::PlantSimulator::create(plant::CylinderSettings{}, {}, plant::LoadProfile{}, {},
                                          kDt, 1);
  IdentifierSettings s;
  s.theta_initial = off_by(0.3);
  ThetaIdentifier id(s);
  const Signal u = sine(10.0, 1.0);
  Sensors sensors;
  double u_prev = 0.0;
  for (long k = 1; k <= 20000; ++k) {
    const Measurement m = sensors.read(p, static_cast<double>(k) * kDt);
    const bool in_gap = k % stall_every < gap_samples;
    if (!in_gap || !gaps) id.update(m, u_prev, true, static_cast<double>(k) * kDt);
    if (!in_gap) {  // the controller writes a command, acting over [t_k, t_k+1) and on
      u_prev = u.evaluate(static_cast<double>(k) * kDt)[0];
      id.note_current(static_cast<double>(k + 1) * kDt, u_prev);
    }
    p.step(u_prev);
  }
  return id.theta();
}

TEST(Identification, StallsDoNotMoveTheta) {
  // A stall every 0.5 s, each a gap of 3 or of 10 plant samples. Across each the identifier
  // runs its filters on the straight line between the samples around it with the currents
  // that acted (the last command, held), and after a gap of more than two periods the
  // estimators wait six filter time constants, so that a gap costs samples, not accuracy:
  // theta of rows 2 and 4 stays close to that of the same run seen without gaps. Measured:
  // 0.002 % (3) and 0.040 % (10); bounds 0.01 % and 0.06 % (5x and 1.5x the measured; the
  // 10-sample bound was 0.03 % for the 0.010 % measured before the wait, whose lost samples
  // moved the figure: the bound moved with the design, and the fault below still fails it).
  // The filters fed the last sample held across the gaps, without the wait, moved them by
  // 0.065 % and 0.547 %; the straight line without the wait 0.002 % and 0.010 % here, but the
  // adaptive loop's fast pressure and spool are no straight line over a stall, and theta
  // drifted off in real time.
  for (const auto& [gap, bound] : {std::pair{3, 1e-4}, std::pair{10, 6e-4}}) {
    const Theta seen = identify_through_stalls(500, gap, false);
    const Theta stalled = identify_through_stalls(500, gap, true);
    double worst = 0.0;
    for (int i : {kT21, kT22, kT23, kT24, kT41, kT42}) {
      worst = std::max(worst, std::abs(rel(stalled[i], seen[i])));
    }
    std::printf(
        "gaps of %d samples every 0.5 s: rows 2 and 4 within %.3f %% of the same run without "
        "gaps (theta22 %+.3f %%)\n",
        gap, 100 * worst, 100 * rel(stalled[kT22], seen[kT22]));
    EXPECT_LE(worst, bound) << gap;
  }
}

TEST(Tracking, CompensationOfTheLoopDelayRecoversZeroDelayAccuracy) {
  // The rig's timing: the controller samples half a period after the plant, and the plant
  // applies each command from its next sample. The law that knows it predicts the state to
  // that instant and aims the reference there.
  const Tracking ideal = track(ControlMode::kBackstepping, kTable5, kTable2SetValues);
  const Tracking compensated =
      track(ControlMode::kBackstepping, kTable5, kTable2SetValues, true, true, 0.5);
  const Tracking naive =
      track(ControlMode::kBackstepping, kTable5, kTable2SetValues, true, false, 0.5);
  RecordProperty("ideal_rms_mm", std::to_string(ideal.steady_rms * 1e3));
  RecordProperty("compensated_rms_mm", std::to_string(compensated.steady_rms * 1e3));
  RecordProperty("naive_rms_mm", std::to_string(naive.steady_rms * 1e3));
  std::printf("steady rms: no delay %.4f mm, delay compensated %.4f mm, not compensated %.4f mm\n",
              ideal.steady_rms * 1e3, compensated.steady_rms * 1e3, naive.steady_rms * 1e3);
  // Measured 0.0019 (no delay), 0.0018 (compensated), 0.055 mm (not): bounds 1.5x the ideal
  // and 10x the compensated figure.
  EXPECT_LT(compensated.steady_rms, 1.5 * ideal.steady_rms);
  EXPECT_GT(naive.steady_rms, 10.0 * compensated.steady_rms);
}
