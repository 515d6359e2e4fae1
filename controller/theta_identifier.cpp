#include "controller/theta_identifier.hpp"

#include <cmath>
#include <string>

#include "core/checks.hpp"

namespace hil::control {

Expected<void> IdentifierSettings::validate() const {
  Checks theta("controller.theta_initial");
  for (int i = 0; i < kThetaCount && model_given; ++i) {
    theta.finite(kThetaNames[i], theta_initial[i])
        .that(theta_initial[i] != 0.0, kThetaNames[i],
              "must be non-zero (it also scales the estimator)");
  }
  Checks valve_checks("controller.valve");
  valve_checks.above("supply_pressure_pa", valve.supply_pressure_pa, 0.0)
      .above("tanh_gain_per_m", valve.tanh_gain_per_m, 0.0);
  return Checks("controller.identification")
      .nested(theta.result())
      .nested(valve_checks.result())
      .range_open_low("forgetting", rls.forgetting, 0.0, 1.0)
      .range_open_low("initial_covariance", rls.initial_covariance, 0.0, 1e12)
      .range_open_low("max_trace", rls.max_trace, 0.0, 1e15)
      .that(rls.max_trace >= rls.initial_covariance, "max_trace", "must be >= initial_covariance")
      .range_open_low("svf_lambda_rad_per_s", svf_lambda_rad_per_s, 0.0, 0.5 / dt_s)
      .range("monitor_every", monitor_every, 1, 1e6)
      .at_least("trusted_condition", trusted_condition, 1.0)
      .range("trusted_min_samples", static_cast<double>(trusted_min_samples), 0.0, 1e12)
      .range("resume_after_s", resume_after_s, 0.0, 3600.0)
      .range("stall_hold_s", stall_hold_s, 0.0, 60.0)
      .range("min_direction_snr", min_direction_snr, 1.0, 1e12)
      .result();
}

namespace {
// A gap of more than kShortGap periods (a stall, not a slip of the clocks) is bridged, but the
// estimators then wait stall_hold_s: under the adaptive loop's backstepping the pressure and
// the spool move faster than a straight line over a few milliseconds, and learning at once
// from the bridged filters let theta drift off (rows 2 and 4 at 10-190 % in heavy weather).
constexpr long kShortGap = 2;
}  // namespace

ThetaIdentifier::ThetaIdentifier(const IdentifierSettings& s)
    : s_(s),
      svf_(SvfCoefficients::make(s.svf_lambda_rad_per_s, s.dt_s)),
      stall_hold_(static_cast<int>(std::lround(s.stall_hold_s / s.dt_s))),
      resume_samples_(std::lround(s.resume_after_s / s.dt_s)) {
  gains_ = noise_gains(svf_, s.dt_s, s.svf_lambda_rad_per_s, std::abs(s.theta_initial[kT41]));
  for (int i = 0; i < 3; ++i) kink_h_power_[i] = std::pow(s.dt_s, i + 2);
  row_noise_ = row_noise(s.sensor_noise_rms, gains_);
  reset(s.theta_initial);
}

void ThetaIdentifier::reset(const Theta& t0) noexcept {
  const auto& t = t0;
  const auto& sc = s_.theta_initial;
  row2_.reset({t[kT21], t[kT22], t[kT23], t[kT24]},
              Eigen::Vector4d(sc[kT21], sc[kT22], sc[kT23], sc[kT24]).cwiseAbs(), s_.rls);
  row3_.reset({t[kT31], t[kT32], t[kT33]}, Eigen::Vector3d(sc[kT31], sc[kT32], sc[kT33]).cwiseAbs(),
              s_.rls);
  row4_.reset({t[kT41], t[kT42]}, Eigen::Vector2d(sc[kT41], sc[kT42]).cwiseAbs(), s_.rls);
  theta_ = t0;
  cond_ = {INFINITY, INFINITY, INFINITY};
  started_ = false;
  count_ = 0;
}

std::array<double, ThetaIdentifier::kSignals> ThetaIdentifier::inputs(const Measurement& m,
                                                                      double u_ma) const noexcept {
  return inputs(m, u_ma, s_.valve.orifice_root(m.load_pressure_pa, m.spool_position_m));
}

std::array<double, ThetaIdentifier::kSignals> ThetaIdentifier::inputs(const Measurement& m,
                                                                      double u_ma,
                                                                      double root) const noexcept {
  return {m.position_m,
          m.velocity_m_per_s,
          m.load_pressure_pa,
          m.spool_position_m,
          m.load_force_n,
          u_ma,
          root * m.spool_position_m};
}

void ThetaIdentifier::restart_filters(const Measurement& m, double u_ma) noexcept {
  const std::array<double, kSignals> v = inputs(m, u_ma);
  for (int i = 0; i < kSignals; ++i) filter_[i].reset(v[i]);
  for (auto& f : mean_rate_) f.reset(0.0);
  stencil_n_ = 0;
  // Eight time constants of the double pole: the start-up transient has then decayed to about
  // (1 + 8) e^-8 ~ 3e-3 of the initial mismatch.
  warmup_ = s_.method != DerivativeMethod::kBackwardDifference
                ? static_cast<int>(std::ceil(8.0 / (s_.svf_lambda_rad_per_s * s_.dt_s)))
                : 1;
}

void ThetaIdentifier::bridge(const Measurement& m, long periods) noexcept {
  // The missed samples on the straight line from prev_ to m, each held over its period like
  // a real one, with the current that acted over it (the staircase's mean of two, as for a
  // real sample). For a smooth signal the filters' error from the line is second order in the
  // gap (StallsDoNotMoveTheta); after a stall's gap the estimators still wait (kShortGap).
  const double n = static_cast<double>(periods);
  const long k0 = std::lround(t_prev_s_ / s_.dt_s);
  double u = u_prev2_;
  for (long j = 1; j < periods; ++j) {
    const auto slot = static_cast<std::size_t>(k0 + j) % kCurrents;
    const double before = u;
    if (current_k_[slot] == k0 + j) u = current_ma_[slot];  // else a period not run: held
    const auto v = inputs(between(prev_, m, static_cast<double>(j - 1) / n), 0.5 * (u + before));
    for (int i = 0; i < kSignals; ++i) filter_[i].update(svf_, v[i]);
  }
  prev_ = between(prev_, m, (n - 1.0) / n);
  u_prev2_ = u;
  if (periods > kShortGap) held_ = std::max(held_, stall_hold_);
}

void ThetaIdentifier::update(const Measurement& m, double u_prev_ma, bool valid,
                             double t_s) noexcept {
  if (!valid || !m.finite() || !std::isfinite(u_prev_ma)) {
    frozen_ = true;
    started_ = false;  // the filters restart once the data are healthy again
    healthy_run_ = 0;
    return;
  }
  if (frozen_) {
    if (++healthy_run_ <= resume_samples_) return;
    frozen_ = false;
  }
  if (!started_) {
    restart_filters(m, u_prev_ma);
    prev_ = m;
    t_prev_s_ = t_s;
    u_prev2_ = u_prev_ma;
    started_ = true;
    return;
  }
  // Periods since the last sample, on our clock (at least one: the loop gives new samples).
  const long periods = std::max(1L, std::lround((t_s - t_prev_s_) / s_.dt_s));
  if (periods > 1 && s_.method == DerivativeMethod::kIntervalMeans) {
    // Each interval's equation holds by itself, so the filters may run on across a gap: only
    // the quadrature needs its stencil of samples in a row again.
    stencil_n_ = 0;
  } else if (periods > 1) {
    if (s_.method != DerivativeMethod::kStateVariableFilter) {
      // A backward difference across a gap is no derivative: start again from this sample.
      prev_ = m;
      t_prev_s_ = t_s;
      u_prev2_ = u_prev_ma;
      return;
    }
    if (periods > static_cast<long>(kCurrents)) {
      // Longer than the currents kept (and than any straight line is worth): the filters
      // start again from this sample, with their warm-up.
      started_ = false;
      update(m, u_prev_ma, valid, t_s);
      return;
    }
    bridge(m, periods);
  }
  t_prev_s_ = t_s;
  const ValveConstants& vc = s_.valve;
  Eigen::Vector4d phi2;
  Eigen::Vector3d phi3;
  Eigen::Vector2d phi4;
  double y2, y3, y4;
  if (s_.method == DerivativeMethod::kIntervalMeans) {
    if (!interval_means(m, u_prev_ma)) {
      prev_ = m;
      u_prev2_ = u_prev_ma;
      return;
    }
    const auto f = [&](Signal sig) { return filter_[sig].value(); };
    phi2 << -f(kX1), -f(kX2), -f(kF), f(kX3);
    phi3 << -f(kX2), -f(kX3), f(kRoot);
    phi4 << -f(kX4), f(kU);
    y2 = mean_rate_[0].value();
    y3 = mean_rate_[1].value();
    y4 = mean_rate_[2].value();
  } else if (s_.method == DerivativeMethod::kStateVariableFilter) {
    // Inputs held over [t_k-1, t_k): samples at t_k-1 (a staircase lags h/2), and the mean of
    // the two last valve currents (the same h/2 lag), so both sides of Eq. 13 see one delay.
    const std::array<double, kSignals> v = inputs(prev_, 0.5 * (u_prev_ma + u_prev2_));
    for (int i = 0; i < kSignals; ++i) filter_[i].update(svf_, v[i]);
    const auto f = [&](Signal sig) { return filter_[sig].value(); };
    phi2 << -f(kX1), -f(kX2), -f(kF), f(kX3);
    phi3 << -f(kX2), -f(kX3), f(kRoot);
    phi4 << -f(kX4), f(kU);
    y2 = filter_[kX2].derivative();
    y3 = filter_[kX3].derivative();
    y4 = filter_[kX4].derivative();
  } else {
    // The paper's way: backward differences against the newest sample's regressor.
    const double h = s_.dt_s;
    y2 = (m.velocity_m_per_s - prev_.velocity_m_per_s) / h;
    y3 = (m.load_pressure_pa - prev_.load_pressure_pa) / h;
    y4 = (m.spool_position_m - prev_.spool_position_m) / h;
    const double root = vc.orifice_root(m.load_pressure_pa, m.spool_position_m);
    phi2 << -m.position_m, -m.velocity_m_per_s, -m.load_force_n, m.load_pressure_pa;
    phi3 << -m.velocity_m_per_s, -m.load_pressure_pa, root * m.spool_position_m;
    phi4 << -m.spool_position_m, u_prev_ma;
  }
  prev_ = m;
  u_prev2_ = u_prev_ma;
  if (warmup_ > 0) {
    --warmup_;
    return;
  }
  if (held_ > 0) {
    --held_;
    return;
  }
  learn(phi2, y2, phi3, y3, phi4, y4);
  if (++count_ % s_.monitor_every == 0) {
    cond_ = {row2_.condition_number(), row3_.condition_number(), row4_.condition_number()};
  }
  publish();
}

void ThetaIdentifier::publish() noexcept {
  const bool comp = compensating();
  const Theta& t = theta_;
  const double snr = s_.min_direction_snr;
  const Eigen::Vector4d a = comp ? row2_.theta_compensated({t[kT21], t[kT22], t[kT23], t[kT24]},
                                                           snr, &held_directions_[0])
                                 : row2_.theta();
  const Eigen::Vector3d b =
      comp ? row3_.theta_compensated({t[kT31], t[kT32], t[kT33]}, snr, &held_directions_[1])
           : row3_.theta();
  const Eigen::Vector2d c =
      comp ? row4_.theta_compensated({t[kT41], t[kT42]}, snr, &held_directions_[2]) : row4_.theta();
  theta_ = {a[0], a[1], a[2], a[3], b[0], b[1], b[2], c[0], c[1]};
}

bool ThetaIdentifier::trusted() const noexcept {
  if (count_ < s_.trusted_min_samples) return false;
  for (double c : cond_) {
    if (!(c <= s_.trusted_condition)) return false;
  }
  return true;
}

}  // namespace hil::control
