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
#include "controller/reference.hpp"
#include "controller/rls.hpp"
#include "controller/sensor_guard.hpp"
#include "controller/state_variable_filter.hpp"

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
  auto& gains = s.law_values[slot_of(ControlMode::kBackstepping)];
  gains[2] = 0.0;
  auto r = ControlLaw::create(s);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("k3"), std::string::npos);
  gains[2] = 1.0;
  s.identification.theta_initial[kT33] = 0.0;
  r = ControlLaw::create(s);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("theta33"), std::string::npos);
}
