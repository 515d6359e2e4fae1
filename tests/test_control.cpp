// hil::control unit tests: references, the state-variable filter, RLS, PID and the safety of
// the law. Accuracy against the plant is in test_closed_loop.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "controller/control_law.hpp"
#include "controller/edge_phase_lock.hpp"
#include "controller/identifier_checkpoints.hpp"
#include "controller/plant_sample_tracker.hpp"
#include "controller/reference.hpp"
#include "controller/rls.hpp"
#include "controller/sensor_guard.hpp"
#include "controller/state_variable_filter.hpp"
#include "controller/trigger_grid.hpp"

using namespace hil;
using namespace hil::control;

namespace {

// Central differences of evaluate() against the analytic derivatives.
// The central difference's error relative to 1 + |derivative|: its truncation (h^2/6 times the
// next derivative) and rounding (1e-16 |value| / h); measured at most 1.0e-6 on the signals
// below (deterministic arithmetic); bound 1e-5.
constexpr double kTolerance = 1e-5;
double expect_consistent_derivatives(const Signal& s, double t0, double t1) {
  const double h = 1e-5;
  double worst = 0.0;
  for (double t = t0; t < t1; t += (t1 - t0) / 37.0) {
    const auto d = s.evaluate(t);
    const auto p = s.evaluate(t + h), m = s.evaluate(t - h);
    for (int i = 0; i < 4; ++i) {
      const double numeric = (p[i] - m[i]) / (2 * h);
      const double err = std::abs(numeric - d[i + 1]) / (1.0 + std::abs(d[i + 1]));
      worst = std::max(worst, err);
      EXPECT_LT(err, kTolerance) << "order " << i + 1 << " at t=" << t;
    }
  }
  std::printf("worst central-difference error %.3g\n", worst);
  return worst;
}

}  // namespace

TEST(Reference, MultiSineDerivatives) {
  Signal s;
  s.kind = SignalKind::kMultiSine;
  s.tone_count = 2;
  s.tones[0] = {4.0, 1.0, 0.0};
  s.tones[1] = {3.0, 5.0, 0.3};
  expect_consistent_derivatives(s, 0.0, 2.0);
  EXPECT_NEAR(s.evaluate(0.25)[0], 4.0 + 3.0 * std::sin(2 * std::numbers::pi * 1.25 + 0.3), 1e-12);
}

TEST(Reference, SmoothTrapezoidAndRateLimitedStep) {
  Signal s;
  s.kind = SignalKind::kSmoothTrapezoid;
  s.amplitude = 0.05;
  s.ramp_s = 0.5;
  s.hold_s = 1.0;
  s.period_s = 4.0;
  expect_consistent_derivatives(s, 0.01, 3.9);
  EXPECT_NEAR(s.evaluate(1.0)[0], 0.05, 1e-12);
  EXPECT_NEAR(s.evaluate(3.5)[0], 0.0, 1e-12);
  Signal r;
  r.kind = SignalKind::kRateLimitedStep;
  r.amplitude = 0.02;
  r.max_rate = 0.1;
  r.start_s = 0.5;
  expect_consistent_derivatives(r, 0.51, 1.5);
  double peak = 0.0;
  for (double t = 0; t < 2; t += 1e-4) peak = std::max(peak, r.evaluate(t)[1]);
  EXPECT_NEAR(peak, 0.1, 1e-3);
  EXPECT_NEAR(r.evaluate(5.0)[0], 0.02, 1e-12);
}

TEST(Reference, ChirpDerivatives) {
  Signal s;
  s.kind = SignalKind::kChirp;
  s.amplitude = 0.01;
  s.f0_hz = 0.2;
  s.f1_hz = 3.0;
  s.duration_s = 10.0;
  expect_consistent_derivatives(s, 0.0, 9.9);
}

TEST(Reference, ValidationNamesTheKey) {
  Signal s;
  s.kind = SignalKind::kMultiSine;
  auto r = s.validate("controller.reference");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("controller.reference.tones"), std::string::npos);
}

TEST(StateVariableFilter, DerivativeOfASineWithoutDifferentiation) {
  // s H x of x = sin(w t) equals H applied to x' = w cos(w t), in steady state.
  const double dt = 1e-3, lambda = 60.0, w = 2 * std::numbers::pi;
  const auto c = SvfCoefficients::make(lambda, dt);
  StateVariableFilter fx, fdx;
  for (int k = 0; k < 5000; ++k) {
    const double t = (k + 0.5) * dt;  // mid-sample: the held staircase lags h/2
    fx.update(c, std::sin(w * t));
    fdx.update(c, w * std::cos(w * t));
  }
  // Within O((lambda h)^2): the staircase input's own error, far below the 0.5 % targets.
  EXPECT_NEAR(fx.derivative(), fdx.value(), 1e-3 * w);
  // DC gain 1.
  StateVariableFilter f1;
  for (int k = 0; k < 5000; ++k) f1.update(c, 3.0);
  EXPECT_NEAR(f1.value(), 3.0, 1e-9);
  EXPECT_NEAR(f1.derivative(), 0.0, 1e-9);
}

TEST(Rls, RecoversParametersSpanningSixteenDecades) {
  // y = phi . theta with theta from theta24 (6.4e-6) to theta33 (8.9e10): 16.1 decades, as in
  // the paper's theta; each regressor sized so that its term matters, y noisy.
  Rls<4> rls;
  const Eigen::Vector4d truth(6.371e-6, 372.3369, 6.6652e10, 8.8794e10);
  EXPECT_GT(std::log10(truth.maxCoeff() / truth.minCoeff()), 16.0);
  rls.reset(truth * 0.7, truth * 0.7, RlsSettings{});
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    const double t = k * 1e-3;
    Eigen::Vector4d phi(1e16 * std::sin(2.1 * t + 1.0), -4e7 * std::sin(6.28 * t + 0.3),
                        -0.8 * std::cos(6.28 * t), 0.7 * std::sin(31.4 * t));
    rls.update(phi, phi.dot(truth) * (1.0 + 1e-6 * n(rng)));
  }
  const Eigen::Vector4d est = rls.theta();
  // All four within 0.1 % (the test had three, over 8.4 decades, not the 16 of its name).
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(est[i] / truth[i], 1.0, 1e-3) << i;
  // The scaled problem stays well conditioned (measured 15; bound 50): unscaled, the
  // regressors' magnitudes alone (1e16 down to 0.7) would put it near 1e32.
  const double cond = rls.condition_number();
  RecordProperty("condition_number", std::to_string(cond));
  std::printf("condition number of the scaled information matrix: %.3g\n", cond);
  EXPECT_LT(cond, 50.0) << cond;
}

TEST(Rls, ForgettingTracksAChange) {
  Rls<2> rls;
  RlsSettings s;
  s.forgetting = 0.995;
  rls.reset({1.0, 1.0}, {1.0, 1.0}, s);
  Eigen::Vector2d truth(2.0, -3.0);
  for (int k = 0; k < 4000; ++k) {
    if (k == 2000) truth = {2.5, -2.0};
    Eigen::Vector2d phi(std::sin(0.01 * k), std::cos(0.037 * k));
    rls.update(phi, phi.dot(truth));
  }
  EXPECT_NEAR(rls.theta()[0], 2.5, 1e-3);
  EXPECT_NEAR(rls.theta()[1], -2.0, 1e-3);
  EXPECT_LE(rls.covariance().trace(), 1e6 * (1 + 1e-12));
}

TEST(Pid, ProportionalActionSaturatesAndIntegratorDoesNotWindUp) {
  PidSettings g;
  g.ki = 100.0;
  Pid pid(g);
  double u = 0.0;
  for (int k = 0; k < 1000; ++k) u = pid.update(0.05, 1e-3);  // 50 mA demanded
  EXPECT_DOUBLE_EQ(u, 10.0);
  // After the error reverses, the output leaves saturation at once: no wound-up integral.
  u = pid.update(-0.001, 1e-3);
  EXPECT_LT(u, 0.0);
  Pid p2{PidSettings{}};
  EXPECT_NEAR(p2.update(0.002, 1e-3), 2.0, 1e-7);  // kp e (+ tiny ki) at the first sample
}

TEST(ControlLaw, NonFiniteInputGivesSafeOutputAndFreezesTheEstimator) {
  ControlSettings s;
  s.mode = ControlMode::kAdaptive;
  s.identification.theta_initial = kTable2SetValues;
  s.reference.kind = SignalKind::kMultiSine;
  s.reference.tone_count = 1;
  s.reference.tones[0] = {0.05, 0.5, 0.0};
  auto law = *ControlLaw::create(s);
  Measurement m{0.0, 0.0, 0.0, 0.0, 1000.0};
  for (int k = 0; k < 10; ++k)
    EXPECT_NE(law.update(k * 1e-3, m, SensorVerdict::healthy()).phase, Phase::kSafe);
  m.load_pressure_pa = NAN;
  const auto out = law.update(0.011, m, SensorVerdict::healthy());
  EXPECT_EQ(out.phase, Phase::kSafe);
  EXPECT_EQ(out.u_ma, 0.0);
  EXPECT_TRUE(law.identifier().frozen());
  m.load_pressure_pa = 0.0;
  EXPECT_EQ(law.update(0.012, m, {SensorFault::kSaturated, false, false}).phase,
            Phase::kSafe);  // a flagged sensor
  EXPECT_NE(law.update(0.013, m, SensorVerdict::healthy()).phase, Phase::kSafe);
}

TEST(ControlLaw, RejectsBadSettings) {
  ControlSettings s;
  s.identification.theta_initial = kTable2SetValues;
  s.gains[2] = 0.0;
  auto r = ControlLaw::create(s);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("k3"), std::string::npos);
  s.gains[2] = 1.0;
  s.identification.theta_initial[kT33] = 0.0;
  r = ControlLaw::create(s);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("theta33"), std::string::npos);
}

namespace {

SensorSample healthy_sample(std::uint32_t base_code) {
  SensorSample s;
  for (int i = 0; i < kSensorChannels; ++i)
    s.channel[i].code = base_code + static_cast<std::uint32_t>(i);
  return s;
}

SensorGuard all_noisy_guard(SensorGuardSettings st = {}) {
  std::array<bool, kSensorChannels> noisy{};
  noisy.fill(true);
  return SensorGuard(st, noisy);
}

}  // namespace

TEST(SensorGuard, HealthySamplesAreFitForBoth) {
  SensorGuard g = all_noisy_guard();
  for (std::uint32_t k = 0; k < 1000; ++k) {
    const SensorVerdict v = g.assess(healthy_sample(k % 7));  // codes move: noise
    EXPECT_EQ(v.fault, SensorFault::kNone);
    EXPECT_TRUE(v.control_ok && v.identify_ok);
  }
}

TEST(SensorGuard, EachFaultKindAndItsPrecedence) {
  SensorGuard g = all_noisy_guard();
  SensorSample s = healthy_sample(100);
  s.status = ReadStatus::kNoData;
  EXPECT_EQ(g.assess(s).fault, SensorFault::kNoData);
  s.status = ReadStatus::kError;
  EXPECT_EQ(g.assess(s).fault, SensorFault::kWireError);
  s.status = ReadStatus::kOk;
  s.plant_lost = true;
  s.channel[2].not_a_number = true;  // plant lost comes first
  EXPECT_EQ(g.assess(s).fault, SensorFault::kPlantLost);
  s.plant_lost = false;
  s.channel[1].saturated = true;  // NaN before saturation
  EXPECT_EQ(g.assess(s).fault, SensorFault::kNotANumber);
  s.channel[2].not_a_number = false;
  const SensorVerdict sat = g.assess(s);
  EXPECT_EQ(sat.fault, SensorFault::kSaturated);
  EXPECT_FALSE(sat.control_ok);
  EXPECT_FALSE(sat.identify_ok);
  s.channel[1].saturated = false;
  EXPECT_EQ(g.assess(healthy_sample(3)).fault, SensorFault::kNone);  // clears at once
}

TEST(SensorGuard, FrozenOnlyOnNoisyChannelsAfterTheConfiguredRun) {
  SensorGuardSettings st;
  st.frozen_samples = 20;
  std::array<bool, kSensorChannels> noisy{};
  noisy.fill(true);
  noisy[4] = false;  // the load force channel carries no noise: it may hold one code
  SensorGuard g(st, noisy);
  SensorSample s = healthy_sample(0);
  for (int k = 0; k < 100; ++k) {
    s.channel[0].code = static_cast<std::uint32_t>(k);  // position moves
    s.channel[1].code = static_cast<std::uint32_t>(k % 2);
    s.channel[2].code = static_cast<std::uint32_t>(k % 3);
    s.channel[3].code = static_cast<std::uint32_t>(k % 5);
    EXPECT_EQ(g.assess(s).fault, SensorFault::kNone) << k;  // channel 4 holds, unwatched
  }
  auto others_move = [&] {
    for (int i = 1; i < 4; ++i) s.channel[i].code ^= 1;
  };
  for (int k = 0; k < 20; ++k) {  // channel 0 sticks: 20 repeats are still allowed
    others_move();
    EXPECT_EQ(g.assess(s).fault, SensorFault::kNone) << k;
  }
  others_move();
  const SensorVerdict declared = g.assess(s);
  EXPECT_EQ(declared.fault, SensorFault::kFrozen);
  // The run began with the first sample of the stuck code, 21 samples before: the identifier
  // must forget those. Said once, on the sample the fault is declared.
  EXPECT_EQ(declared.suspect_samples, 21);
  others_move();
  EXPECT_EQ(g.assess(s).suspect_samples, 0);
  s.channel[0].code += 1;  // it moves again
  EXPECT_EQ(g.assess(s).fault, SensorFault::kNone);
  // A saturated channel repeats its end code too: declared frozen later, but the identifier
  // learned nothing from it (unfit from its first sample), so nothing is suspect.
  s.channel[0].saturated = true;
  SensorVerdict v;
  for (int k = 0; k < 22; ++k) {
    others_move();
    v = g.assess(s);
    EXPECT_EQ(v.suspect_samples, 0) << k;
  }
  EXPECT_EQ(v.fault, SensorFault::kSaturated);
  s.channel[0].saturated = false;
  s.channel[0].code += 1;
  EXPECT_EQ(g.assess(s).fault, SensorFault::kNone);
}

TEST(SensorGuard, DroppedRunFreezesTheEstimatorNotTheControl) {
  SensorGuardSettings st;
  st.max_dropped_run = 3;
  SensorGuard g = all_noisy_guard(st);
  for (std::uint32_t k = 0; k < 3; ++k) {
    SensorSample s = healthy_sample(k);
    s.channel[2].dropped = true;
    s.channel[k].dropped = true;                            // runs on other channels do not add up
    EXPECT_EQ(g.assess(s).fault, SensorFault::kNone) << k;  // a few held samples are fine
  }
  SensorSample s = healthy_sample(9);
  s.channel[2].dropped = true;
  const SensorVerdict v = g.assess(s);
  EXPECT_EQ(v.fault, SensorFault::kDropped);
  EXPECT_TRUE(v.control_ok);
  EXPECT_FALSE(v.identify_ok);
  EXPECT_EQ(g.assess(healthy_sample(11)).fault, SensorFault::kNone);  // the run is broken
}

namespace {
// A smooth, exciting measurement at sample k of 1 ms, for the identifier's bookkeeping tests.
Measurement smooth_sample(int k) {
  const double t = k * 1e-3;
  return Measurement{1e-3 * std::sin(3 * t), 3e-3 * std::cos(3 * t), 1e6 * std::sin(7 * t),
                     1e-5 * std::sin(11 * t), 1000.0};
}
// Feeds an identifier smooth samples from sample k on; returns how many it learned from.
struct SmoothFeed {
  ThetaIdentifier& id;
  int k = 0;
  long operator()(int n) {
    const long before = id.updates();
    for (int i = 0; i < n; ++i, ++k) id.update(smooth_sample(k), std::sin(0.01 * k), true, k * 1e-3);
    return id.updates() - before;
  }
};
}  // namespace

TEST(ThetaIdentifier, GapsBridgedHeldOrRestartedByTheirLength) {
  // A gap is the time between two samples' instants. Up to two periods (a slip of the clocks)
  // learning goes on at once; a stall's gap (3 to 128 periods) is bridged and the estimators
  // wait stall_hold_s; a longer one restarts the filters (their warm-up: 8 time constants).
  // (The state-variable filter's derivative; the interval means need none of it: below.)
  IdentifierSettings st;
  st.theta_initial = kTable2SetValues;
  st.method = DerivativeMethod::kStateVariableFilter;
  ThetaIdentifier id(st);
  SmoothFeed feed{id};
  int& k = feed.k;
  ASSERT_GT(feed(600), 0);
  k += 1;                   // one sample missed: two periods
  EXPECT_EQ(feed(10), 10);  // learning at once
  k += 4;                   // a stall: five periods
  EXPECT_EQ(feed(199), 0);  // 0.2 s of waiting (the gap's sample itself is one of them)
  EXPECT_GT(feed(10), 0);
  k += 200;  // longer than the currents kept: the filters start again
  const int warmup = static_cast<int>(std::ceil(8.0 / (st.svf_lambda_rad_per_s * st.dt_s)));
  EXPECT_EQ(feed(warmup), 0);
  EXPECT_GT(feed(10), 0);
}

TEST(ThetaIdentifier, IntervalMeansLearnOnAcrossAGapOnceFourSamplesAreInARow) {
  // Each interval's equation holds by itself, so a gap of any length costs only the samples
  // that refill the quadrature's stencil (four in a row), no bridge and no hold.
  IdentifierSettings st;
  st.theta_initial = kTable2SetValues;
  ASSERT_EQ(st.method, DerivativeMethod::kIntervalMeans);
  ThetaIdentifier id(st);
  SmoothFeed feed{id};
  int& k = feed.k;
  ASSERT_GT(feed(600), 0);
  for (int gap : {1, 4, 300}) {
    k += gap;
    EXPECT_EQ(feed(3), 0) << gap;  // the sample after the gap and two more
    EXPECT_EQ(feed(1), 1) << gap;  // the fourth in a row completes an interval
  }
}

TEST(ThetaIdentifier, FrozenWhileInvalidResumesAfterTheHealthyTime) {
  IdentifierSettings st;
  st.theta_initial = kTable2SetValues;
  st.resume_after_s = 0.05;  // 50 samples at 1 ms
  ThetaIdentifier id(st);
  int k = 0;
  for (; k < 600; ++k) id.update(smooth_sample(k), std::sin(0.01 * k), true, k * 1e-3);
  const long learned = id.updates();
  ASSERT_GT(learned, 0);
  const Theta before = id.theta();
  for (; k < 800; ++k) {
    id.update(smooth_sample(k), std::sin(0.01 * k), false, k * 1e-3);
    EXPECT_TRUE(id.frozen());
  }
  for (; k < 850; ++k) {  // healthy again, but not yet for resume_after_s
    id.update(smooth_sample(k), std::sin(0.01 * k), true, k * 1e-3);
    EXPECT_TRUE(id.frozen()) << k;
  }
  EXPECT_EQ(id.updates(), learned);
  EXPECT_EQ(id.theta(), before);
  for (; k < 1500; ++k) id.update(smooth_sample(k), std::sin(0.01 * k), true, k * 1e-3);
  EXPECT_FALSE(id.frozen());
  EXPECT_GT(id.updates(), learned);  // learning resumed (after the filters' warm-up)
}

TEST(IdentifierCheckpoints, ARewindForgetsTheSuspectRunAndKeepsWhatCameBefore) {
  IdentifierSettings st;
  st.theta_initial = kTable2SetValues;
  ThetaIdentifier id(st);
  ThetaIdentifier clean(st);
  IdentifierCheckpoints cp(id, 200);  // copies 34 samples apart
  int k = 0;
  for (; k < 3000; ++k) {
    id.update(smooth_sample(k), std::sin(0.01 * k), true, k * 1e-3);
    clean.update(smooth_sample(k), std::sin(0.01 * k), true, k * 1e-3);
    cp.after_update(id, k * 1e-3);
  }
  const Theta known = id.theta();
  // 200 samples of a velocity sensor stuck at one value: theta moves.
  Measurement stuck = smooth_sample(k);
  for (; k < 3200; ++k) {
    Measurement m = smooth_sample(k);
    m.velocity_m_per_s = stuck.velocity_m_per_s;
    id.update(m, std::sin(0.01 * k), true, k * 1e-3);
    cp.after_update(id, k * 1e-3);
  }
  ASSERT_NE(id.theta(), known);
  // Declared at sample 3200, its run from 3000: back to a copy from before 3000, which
  // learned from clean samples only (at most 34 + 1 of them fewer than `known`).
  cp.rewind(id, 3000 * 1e-3 - 0.5e-3);
  EXPECT_LE(id.updates(), clean.updates());
  EXPECT_GE(id.updates(), clean.updates() - 35);
  // Exactly the estimate of an identifier that saw only the clean samples, as many of them.
  ThetaIdentifier replay(st);
  for (int j = 0; replay.updates() < id.updates(); ++j) {
    replay.update(smooth_sample(j), std::sin(0.01 * j), true, j * 1e-3);
  }
  EXPECT_EQ(id.theta(), replay.theta());
  // A second rewind as far back finds the same copy; one before any copy, the start.
  const long after_first = id.updates();
  cp.rewind(id, 3000 * 1e-3 - 0.5e-3);
  EXPECT_EQ(id.updates(), after_first);
  cp.rewind(id, -1.0);
  EXPECT_EQ(id.updates(), 0);
  EXPECT_EQ(id.theta(), kTable2SetValues);
}

TEST(ControlLaw, AFrozenSensorDeclaredLateLeavesTheEstimateOfBeforeIt) {
  // The guard's verdict carries the run it needed: the law forgets it. Without the rewind the
  // identifier keeps what 200 stuck samples taught it.
  ControlSettings cs;
  cs.mode = ControlMode::kIdentify;
  cs.identification.theta_initial = kTable2SetValues;
  cs.excitation = Signal{};
  auto law = ControlLaw::create(cs);
  ASSERT_TRUE(law);
  int k = 0;
  auto step = [&](const Measurement& m, const SensorVerdict& v) {
    ControlOutput out = law->update(k * 1e-3, m, v);
    law->finish(out);
    ++k;
  };
  for (; k < 3000;) step(smooth_sample(k), SensorVerdict::healthy());
  const long learned = law->identifier().updates();
  const Measurement stuck = smooth_sample(k);
  for (int i = 0; i < 201;) {
    Measurement m = smooth_sample(k);
    m.velocity_m_per_s = stuck.velocity_m_per_s;
    step(m, SensorVerdict::healthy());
    ++i;
  }
  SensorVerdict frozen{SensorFault::kFrozen, false, false};
  frozen.suspect_samples = 201;
  step(smooth_sample(k), frozen);
  // Back to a copy from before the run: what it learned of the 3000 clean samples, less at most
  // one interval of copies (200 + 5 samples / 6).
  EXPECT_LE(law->identifier().updates(), learned);
  EXPECT_GE(law->identifier().updates(), learned - 36);
  EXPECT_TRUE(law->identifier().frozen());
}

namespace {

// A plant sampling every h from 0 whose sample n is written late by late_ns(n), seen by a
// triggered controller through TriggerGrid; returns own k minus the plant's sample number at
// each counted sample (constant while own time stays on the plant's samples).
template <typename Late>
std::vector<std::int64_t> grid_offsets(int samples, Late late_ns, std::int64_t delay_ns = 200'000) {
  constexpr std::int64_t h = 1'000'000;
  TriggerGrid grid(h, delay_ns);
  std::vector<std::int64_t> offsets;
  std::int64_t k = 0, last_edge = 0;
  for (int n = 1; n < samples; ++n) {
    // An edge is seen when written; a plant catching up writes samples back to back, in order.
    const std::int64_t edge = std::max(n * h + late_ns(n), last_edge + 2'000);
    last_edge = edge;
    const TriggerGrid::Count c = grid.on_edge(edge + delay_ns);
    if (c.periods <= 0) continue;
    k += c.periods;
    // The newest sample written by the read, delay_ns after the edge.
    int newest = n;
    while (newest + 1 < samples &&
           std::max((newest + 1) * h + late_ns(newest + 1), edge) <= edge + delay_ns) {
      ++newest;
    }
    offsets.push_back(k - newest);
  }
  return offsets;
}

int most_common_share_pct(const std::vector<std::int64_t>& v, std::int64_t* mode = nullptr) {
  std::vector<std::int64_t> s = v;
  std::sort(s.begin(), s.end());
  std::size_t best = 0;
  for (std::size_t i = 0, j = 0; i < s.size(); i = j) {
    while (j < s.size() && s[j] == s[i]) ++j;
    if (j - i > best) {
      best = j - i;
      if (mode) *mode = s[i];
    }
  }
  return static_cast<int>(100 * best / s.size());
}

}  // namespace

TEST(EdgePhaseLock, LocksOnTheEarliestOfTheMajorityNotOnTheFirstEdge) {
  constexpr std::int64_t h = 1'000'000;
  std::array<std::int64_t, EdgePhaseLock::kEdges> seen{};
  // The first edge seen 300 us late (a catch-up after a stall), three more back to back after
  // it; the rest on time, seen 5-15 us late: the plant's edges are at multiples of h + 40 us.
  for (std::size_t n = 0; n < seen.size(); ++n) {
    seen[n] = static_cast<std::int64_t>(n + 1) * h + 40'000 + 5'000 +
              500 * static_cast<std::int64_t>(n % 21);
  }
  seen[0] += 300'000;
  for (std::size_t n = 1; n < 4; ++n) seen[n] = seen[0] + static_cast<std::int64_t>(n) * 2'000;
  const EdgePhaseLock::Result r = EdgePhaseLock::lock(seen, h, 20'000);
  ASSERT_TRUE(r.locked);
  // The last edge's period, at the majority's earliest phase (45 us after the plant's grid).
  EXPECT_EQ(r.edge_ns, 20 * h + 45'000 + 500 * 4);
  EXPECT_GT(r.spread_ns, 250'000);
}

TEST(EdgePhaseLock, NoMajorityOnOnePhaseIsNoLock) {
  constexpr std::int64_t h = 1'000'000;
  std::array<std::int64_t, EdgePhaseLock::kEdges> seen{};
  for (std::size_t n = 0; n < seen.size(); ++n) {
    seen[n] = static_cast<std::int64_t>(n + 1) * h + static_cast<std::int64_t>(n) * 47'000 % h;
  }
  EXPECT_FALSE(EdgePhaseLock::lock(seen, h, 20'000).locked);
}

TEST(TriggerGrid, OnTimeEdgesWithJitterCountOnePeriodEach) {
  std::mt19937 rng(3);
  std::exponential_distribution<double> late(1.0 / 20e3);  // poll and wake-up: median 14 us
  std::vector<std::int64_t> lateness(5000);
  for (auto& l : lateness) l = static_cast<std::int64_t>(late(rng));
  const auto off = grid_offsets(5000, [&](int n) { return lateness[n]; });
  std::int64_t mode = -1;
  EXPECT_EQ(most_common_share_pct(off, &mode), 100);
  EXPECT_EQ(mode, 0);
}

TEST(TriggerGrid, APlantFallingBehindAndCatchingUpDoesNotSlipOwnTime) {
  // Twenty times in 6000 samples the plant slows: each sample written 0.2 periods later than
  // the one before, for 8 to 30 samples, then it catches up back to back. Following every edge
  // within a quarter period dragged the grid late with it, and on-time edges after the catch-up
  // were counted a period short: own time a period behind for the rest of the run.
  std::mt19937 rng(11);
  std::vector<std::int64_t> lateness(6000, 0);
  for (int r = 0; r < 20; ++r) {
    const int from = 100 + r * 290;
    const int len = std::uniform_int_distribution<int>(8, 30)(rng);
    for (int i = 0; i < len; ++i) lateness[from + i] = (i + 1) * 200'000;
  }
  const auto off = grid_offsets(6000, [&](int n) { return lateness[n]; });
  // Rows off the constant are those read while the plant was behind; after each catch-up own
  // time is back on the plant's samples (the same offset at the end as at the start).
  std::int64_t mode = -1;
  EXPECT_GT(most_common_share_pct(off, &mode), 90);
  EXPECT_EQ(mode, 0);
  EXPECT_EQ(off.front(), 0);
  EXPECT_EQ(off.back(), 0);
}

TEST(TriggerGrid, FollowsAClockRateErrorAndCountsASilentLine) {
  // A plant clock 500 ppm slow: its edges drift 0.5 us a period; the grid follows (within the
  // poll's jitter) and counts every edge once.
  const auto off = grid_offsets(20000, [](int n) { return static_cast<std::int64_t>(n) * 500; });
  std::int64_t mode = -1;
  EXPECT_EQ(most_common_share_pct(off, &mode), 100);
  EXPECT_EQ(mode, 0);
  TriggerGrid g(1'000'000, 0);
  const TriggerGrid::Count c = g.on_silence();
  EXPECT_EQ(c.periods, 1);
  EXPECT_EQ(c.deadline_ns, 1'000'000);
  // An edge within three quarters of a period of the last sample is passed over.
  EXPECT_LE(g.on_edge(1'700'000).periods, 0);
  EXPECT_EQ(g.on_edge(2'000'000).periods, 1);
}

namespace {

// Two free clocks joined by a heartbeat line: the plant writes beat n at n h plus its wake-up
// jitter (or, stalled, all at once when it resumes); the controller reads at phase + k h (1 +
// clock_error) plus its own. What each read finds, and what the tracker makes of it.
struct BeatWire {
  double h = 1e-3, phase = 0.0, clock_error = 0.0;
  std::mt19937 rng{7};
  std::uint64_t stall_from = 0, stall_to = 0;  // beats written only from stall_to's instant,
  double catch_up_s = 0.0;                     // this far apart
  std::vector<double> written;                 // write time of each beat

  void write_beats(std::size_t n) {
    std::exponential_distribution<double> late(1.0 / 20e-6);  // median 14 us, p99 92 us
    for (std::size_t i = 0; i < n; ++i) {
      double at = static_cast<double>(i) * h + 5e-6 + late(rng);
      if (i >= stall_from && i < stall_to) {
        at = static_cast<double>(stall_to) * h + 5e-6 +
             static_cast<double>(i - stall_from) * catch_up_s;
      }
      if (!written.empty()) at = std::max(at, written.back());  // in order
      written.push_back(at);
    }
  }
  // The newest beat written by time r.
  std::int64_t newest_at(double r) const {
    std::int64_t n = -1;
    for (std::size_t i = 0; i < written.size() && written[i] <= r; ++i)
      n = static_cast<std::int64_t>(i);
    return n;
  }
};

struct TrackerScore {
  int reads = 0, counted = 0, aged = 0, toggled_only = 0, stalled_reads = 0, acted_in_stall = 0;
  int last_misaged = -1;  // the last read whose age was wrong
};

TrackerScore run_tracker(BeatWire& w, int reads, double own_late_mean_s) {
  w.write_beats(static_cast<std::size_t>(reads) + 10);
  PlantSampleTracker tracker({w.h, w.phase, w.clock_error, 0.0, 0.25 * w.h, 0.05 * w.h});
  std::exponential_distribution<double> late(1.0 / own_late_mean_s);
  TrackerScore s;
  std::int64_t last = -1;
  for (int k = 0; k < reads; ++k) {
    const double t = k * w.h;
    const double late_s = late(w.rng);
    const double r = w.phase + t * (1.0 + w.clock_error) + late_s;
    const std::int64_t n = w.newest_at(r);
    const bool toggled = k > 0 && (n % 2) != (last % 2);
    const auto got = tracker.read(t, late_s, toggled);
    const auto expected = static_cast<std::int64_t>(std::floor(r / w.h + 1e-9));
    if (k > 0) {
      ++s.reads;
      s.counted += got.new_samples == n - last;
      s.aged += got.behind == expected - n;
      if (got.behind != expected - n) s.last_misaged = k;
      s.toggled_only += (toggled ? 1 : 0) == n - last;
      const bool in_stall = r > static_cast<double>(w.stall_from + 1) * w.h &&
                            r < static_cast<double>(w.stall_to) * w.h;
      s.stalled_reads += in_stall;
      s.acted_in_stall += in_stall && got.new_samples > 0;
    }
    last = n;
  }
  return s;
}

}  // namespace

TEST(PlantSampleTracker, CountsTheSamplesAsThePhaseCrossesThePlantsInstants) {
  // 100 ppm, the controller's phase starting 0.97 period after the plant's instants and
  // drifting 0.1 us a period: it reaches the next instant after 300 reads, and for hundreds
  // of reads around that the plant's write (5 us + jitter) and our read (+ jitter) race. The
  // line's level alone (toggled: one new sample, else none) misses the double steps and the
  // late writes; the tracker counts them.
  BeatWire w;
  w.phase = 0.97e-3;
  w.clock_error = 100e-6;
  const TrackerScore s = run_tracker(w, 3000, 10e-6);
  std::printf("crossing: %d reads, tracker counted %d and aged %d right; the level alone %d\n",
              s.reads, s.counted, s.aged, s.toggled_only);
  EXPECT_EQ(s.counted, s.reads);
  EXPECT_EQ(s.aged, s.reads);
  EXPECT_LT(s.toggled_only, s.reads - 20);  // the case the tracker is for does occur
}

TEST(PlantSampleTracker, AStalledPlantsSilenceIsNotTakenForNewSamples) {
  // The plant stalls for 10 beats (every other read, by the count, would be "two new
  // samples" on an unchanged level), then writes them back to back.
  BeatWire w;
  w.phase = 0.5e-3;
  w.stall_from = 100;
  w.stall_to = 110;
  const TrackerScore s = run_tracker(w, 300, 5e-6);
  EXPECT_GE(s.stalled_reads, 8);
  EXPECT_EQ(s.acted_in_stall, 0);
  EXPECT_GE(s.counted, s.reads - s.stalled_reads - 1);  // right again after it
}

TEST(PlantSampleTracker, AStallsCatchUpSeenHalfWayIsNotTakenForALatePlant) {
  // The plant writes its 12 missed beats 0.9 period apart, so that reads during the catch-up
  // find it several beats behind, which one bit cannot tell from one; our phase 0.22 period
  // after its instants, where a plant late now and then is plausible. Measured: the last
  // wrong age 1 read after the catch-up (within the run it takes to tell a plant late read after
  // read from our count ahead of it); without that check (the scan of phases, catch-up
  // speeds and stall lengths that found this case): wrong for the rest of the run.
  BeatWire w;
  w.phase = 0.22e-3;
  w.stall_from = 100;
  w.stall_to = 112;
  w.catch_up_s = 0.9e-3;
  const TrackerScore s = run_tracker(w, 400, 5e-6);
  const int caught_up = 112 + 11;
  std::printf("catch-up: last wrong age at read %d (caught up at read %d)\n", s.last_misaged,
              caught_up);
  EXPECT_LT(s.last_misaged, caught_up + 6);
}

TEST(PlantSampleTracker, AReadBehindAPlantWritingLateIsAPeriodOlder) {
  // 1000 ppm fast: our phase falls from 0.3 period by 1 us a read, to the plant's instants
  // after 300 reads; while it is within the plant's write latency of them, each read finds
  // the sample before (a period older than the timing says), then the sample before that.
  BeatWire w;
  w.phase = 0.3e-3;
  w.clock_error = -1000e-6;
  const TrackerScore s = run_tracker(w, 600, 1e-6);
  std::printf("behind: %d reads, tracker counted %d and aged %d right; the level alone %d\n",
              s.reads, s.counted, s.aged, s.toggled_only);
  EXPECT_EQ(s.aged, s.reads);
  EXPECT_EQ(s.counted, s.reads);
}
