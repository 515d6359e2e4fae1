// The sensor guard's verdicts and what the estimator does with them: its gaps, its freeze
// while the data are unfit, and the checkpoints that let a fault declared late take back what
// it learned from the suspect run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "controller/control_law.hpp"
#include "controller/identifier_checkpoints.hpp"
#include "controller/sensor_guard.hpp"

using namespace hil;
using namespace hil::control;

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
    for (int i = 0; i < n; ++i, ++k)
      id.update(smooth_sample(k), std::sin(0.01 * k), true, k * 1e-3);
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

TEST(ThetaIdentifier, IntervalMeansLearnOnAcrossAGapOnceTheStencilIsFull) {
  // Each interval's equation holds by itself, so a gap of any length costs only the samples
  // that refill the quadrature's stencil (six in a row), no bridge and no hold.
  IdentifierSettings st;
  st.theta_initial = kTable2SetValues;
  ASSERT_EQ(st.method, DerivativeMethod::kIntervalMeans);
  ThetaIdentifier id(st);
  SmoothFeed feed{id};
  int& k = feed.k;
  ASSERT_GT(feed(600), 0);
  for (int gap : {1, 4, 300}) {
    k += gap;
    constexpr int kStencil = ThetaIdentifier::kStencil;
    EXPECT_EQ(feed(kStencil - 1), 0) << gap;  // the sample after the gap and four more
    EXPECT_EQ(feed(1), 1) << gap;             // the sixth in a row completes an interval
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
