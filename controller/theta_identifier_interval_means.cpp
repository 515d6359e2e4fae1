// The identifier's interval means (DerivativeMethod::kIntervalMeans, docs/identification.md):
// the exact discrete pairing of each sample interval's mean derivative with the regressors'
// mean over it, and what the sensors' noise does to both.
#include <algorithm>
#include <cmath>

#include "controller/theta_identifier.hpp"

namespace hil::control {

namespace {
using Id = ThetaIdentifier;

// The mean over the middle interval of six equally spaced samples, exact for quintics.
constexpr std::array<double, 6> kMeanWeights = {11.0 / 1440,  -93.0 / 1440, 802.0 / 1440,
                                                802.0 / 1440, -93.0 / 1440, 11.0 / 1440};
static_assert(kMeanWeights.size() == Id::kStencil);

// (t)_+^m / m!: a kink of order m at t = 0, in units of the sample period.
constexpr double ramp(double t, int m) {
  double v = 1.0;
  for (int i = 1; i <= m; ++i) v *= t / i;
  return t > 0.0 ? v : 0.0;
}

// What the mean rule makes of a unit jump of the m-th derivative at sample j, less the true
// mean of it over the interval: the rule's error on a signal with that kink, per h^m.
constexpr double kink_error(int m, int j) {
  double rule = 0.0;
  for (int i = 0; i < Id::kStencil; ++i) rule += kMeanWeights[i] * ramp(i - j, m);
  return rule - (ramp(Id::kB - j, m + 1) - ramp(Id::kA - j, m + 1));
}

// The valve's current steps at each sample, so the spool's rate jumps there, and with it the
// second and third derivatives of x3 (through the orifice flow), the third and fourth of x2,
// the fourth and fifth of x1: every signal is smooth inside an interval and kinked at the
// samples. At the two-tone input a polynomial rule across the kinks puts x3's mean 5.1 Pa rms
// off, 8.4 Pa per m/s of x2, which row 2 learns as theta22 +0.035 %; with the rule's errors
// on the kinks taken off, 0.08 Pa rms and 0.10 Pa per m/s (against a 64 times finer integral).
template <int M>
constexpr std::array<double, Id::kStencil> kink_errors() {
  std::array<double, Id::kStencil> e{};
  for (int j = 0; j < Id::kStencil; ++j) e[j] = kink_error(M, j);
  return e;
}
constexpr std::array<std::array<double, Id::kStencil>, 4> kKinkError = {
    kink_errors<2>(), kink_errors<3>(), kink_errors<4>(), kink_errors<5>()};

// The weight of the later sample in the mean of an exponential through two samples, e^-a apart
// in rate: x(tau) = x_a + (x_b - x_a) (1 - e^(-a tau)) / (1 - e^-a), tau in [0, 1], has the mean
// x_a + (x_b - x_a) (1 / (1 - e^-a) - 1 / a). Near a = 0 its series (the difference cancels).
double exponential_mean_weight(double a) {
  if (a < 1e-3) return 0.5 + a / 12.0 - a * a * a / 720.0;
  return 1.0 / -std::expm1(-a) - 1.0 / a;
}
}  // namespace

ThetaIdentifier::NoiseGains ThetaIdentifier::noise_gains(const SvfCoefficients& c, double dt_s,
                                                         double lambda_rad_per_s,
                                                         double spool_rate_per_s) {
  // A unit impulse on one sample enters the stencils that hold it, with the weights of each
  // use, and then the filter's impulse response: run it to where it has died out.
  const double w = exponential_mean_weight(spool_rate_per_s * dt_s);
  std::array<double, kStencil> spool{}, orifice{}, rate{};
  spool[kA] = 1.0 - w;
  spool[kB] = w;
  orifice[kA] = orifice[kB] = 0.5;
  rate[kA] = 1.0 / dt_s;  // the sign the compensation in learn() takes
  rate[kB] = -1.0 / dt_s;
  StateVariableFilter fm, fs, fo, fr;
  NoiseGains g;
  const long n = kStencil + std::lround(40.0 / (lambda_rad_per_s * dt_s));  // e^-40 of it left
  for (long k = 0; k < n; ++k) {
    // Stencil k holds the sample as its entry kStencil - 1 - k (the newest first).
    const long j = kStencil - 1 - k;
    const auto at = [&](const std::array<double, kStencil>& weights) {
      return j >= 0 ? weights[static_cast<std::size_t>(j)] : 0.0;
    };
    fm.update(c, at(kMeanWeights));
    fs.update(c, at(spool));
    fo.update(c, at(orifice));
    fr.update(c, at(rate));
    g.mean += fm.value() * fm.value();
    g.spool_mean += fs.value() * fs.value();
    g.orifice += fo.value() * fo.value();
    g.rate_with_mean += fr.value() * fm.value();
    g.rate_with_spool_mean += fr.value() * fs.value();
  }
  return g;
}

ThetaIdentifier::FlowGains ThetaIdentifier::orifice_flow_gains(const ValveConstants& v, double x3,
                                                               double x4) noexcept {
  const double th = std::tanh(v.tanh_gain_per_m * x4);
  const double dp = v.supply_pressure_pa - th * x3;
  const double root = std::sqrt(std::abs(dp));
  if (!(root > 0.0)) return {root, 0.0, 0.0};
  const double sign = std::copysign(1.0, dp);
  const double d_dp_dx4 = -v.tanh_gain_per_m * (1.0 - th * th) * x3;
  return {root, root + x4 * sign * d_dp_dx4 / (2.0 * root), -x4 * sign * th / (2.0 * root)};
}

ThetaIdentifier::Kinks ThetaIdentifier::kinks() const noexcept {
  // At sample j the current steps by du: the spool's rate jumps by theta42 du and its
  // acceleration by -theta41 times that. x3's second derivative jumps by theta33 d(root x4)/dx4
  // times the first; its third by that times x3's own response, -theta32 - theta41 +
  // theta33 d(root x4)/dx3. The first and last samples' kinks leave the stencil one polynomial
  // piece: no error.
  Kinks k;
  const Theta& t = theta_;
  for (int j = 1; j + 1 < kStencil; ++j) {
    const double du = currents_ma_[j] - currents_ma_[j - 1];
    const FlowGains& g = flow_gains_[j];
    k.jump2[j] = t[kT33] * t[kT42] * g.per_x4 * du;
    k.jump3[j] = k.jump2[j] * (-t[kT32] - t[kT41] + t[kT33] * g.per_x3);
  }
  return k;
}

double ThetaIdentifier::Kinks::at(int j, double t_periods, double h) const noexcept {
  return h * h * (jump2[j] * ramp(t_periods - j, 2) + h * jump3[j] * ramp(t_periods - j, 3));
}

double ThetaIdentifier::orifice_flow_mean(const Kinks& k, double a, double span) const noexcept {
  // sqrt(|p_s - tanh(k_a x4) x3|) x4 over the interval [t_kA, t_kB]. The spool answers the
  // held current as a first-order lag, so inside the interval x4 is an exponential through its
  // two samples (rate theta41, the estimate: well known): a polynomial rule across the kinks
  // at the samples is off by 2e-5, which row 3's near-cancelling flows amplify into a percent
  // of theta31..33. x3 by cubic Hermite with fourth-order slopes, on its samples with the
  // kinks taken out and put back inside the interval. Three-point Gauss-Legendre.
  const auto& f = stencil_;
  const double h = s_.dt_s;
  std::array<double, kStencil> x3{};  // without the kinks
  for (int i = 0; i < kStencil; ++i) {
    x3[i] = f[i][kX3];
    for (int j = 1; j < i; ++j) x3[i] -= k.at(j, i, h);
  }
  const auto slope = [&](int i) {  // dx3/dt at sample i, times h
    return (x3[i - 2] - 8.0 * x3[i - 1] + 8.0 * x3[i + 1] - x3[i + 2]) / 12.0;
  };
  const double x4a = f[kA][kX4], x4b = f[kB][kX4];
  const double x3a = x3[kA], x3b = x3[kB], m3a = slope(kA), m3b = slope(kB);
  static constexpr double kNode[3] = {0.5 - 0.3872983346207417, 0.5, 0.5 + 0.3872983346207417};
  static constexpr double kWeight[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double tau = kNode[i];
    const double x4 = x4a + (x4b - x4a) * (-std::expm1(-a * tau)) / span;
    const double t2 = tau * tau, t3 = t2 * tau;
    double p = (2 * t3 - 3 * t2 + 1) * x3a + (t3 - 2 * t2 + tau) * m3a + (-2 * t3 + 3 * t2) * x3b +
               (t3 - t2) * m3b;
    for (int j = 1; j <= kA; ++j) p += k.at(j, kA + tau, h);
    sum += kWeight[i] * s_.valve.orifice_root(p, x4) * x4;
  }
  return sum;
}

bool ThetaIdentifier::interval_means(const Measurement& m, double u_prev_ma) noexcept {
  // The stencil of samples k-5..k around the interval [t_k-3, t_k-2]; u_prev_ma was held over
  // [t_k-1, t_k], the interval's current over [t_k-3, t_k-2].
  for (int j = 0; j + 1 < kStencil; ++j) stencil_[j] = stencil_[j + 1];
  for (int j = 0; j + 1 < kStencil; ++j) flow_gains_[j] = flow_gains_[j + 1];
  flow_gains_[kStencil - 1] = orifice_flow_gains(s_.valve, m.load_pressure_pa, m.spool_position_m);
  stencil_[kStencil - 1] = inputs(m, u_prev_ma, flow_gains_[kStencil - 1].root);
  for (std::size_t j = 0; j + 1 < currents_ma_.size(); ++j) currents_ma_[j] = currents_ma_[j + 1];
  currents_ma_.back() = u_prev_ma;
  stencil_n_ = std::min(stencil_n_ + 1, kStencil);
  if (stencil_n_ < kStencil) return false;
  const auto& f = stencil_;
  const double h = s_.dt_s;
  const Kinks k = kinks();
  // x3's kinks are x2's one derivative higher and x1's two, times theta24 (x2' = theta24 x3
  // + ...); the load force has none.
  const auto mean = [&](int i) {
    double sum = 0.0;
    for (int j = 0; j < kStencil; ++j) sum += kMeanWeights[j] * f[j][i];
    if (i != kX1 && i != kX2 && i != kX3) return sum;
    const int order = i == kX3 ? 0 : i == kX2 ? 1 : 2;  // kKinkError's row for x3's jump2
    const double scale = kink_h_power_[order] * (i == kX3 ? 1.0 : theta_[kT24]);
    for (int j = 0; j < kStencil; ++j) {
      sum -=
          scale * (kKinkError[order][j] * k.jump2[j] + h * kKinkError[order + 1][j] * k.jump3[j]);
    }
    return sum;
  };
  // The spool answers the held current as a first-order lag: inside the interval x4 is an
  // exponential through its two samples (rate theta41, well known), whose mean is exact where
  // a polynomial across the kinks at the samples puts row 4 off by -0.0036 %.
  // One expm1 for both: the orifice flow's exponential (theta41 at least 1e-9) and the mean
  // weight (theta41 at least 0), the same a wherever the weight takes its expm1 (a >= 1e-3).
  const double a = std::max(theta_[kT41], 1e-9) * h;
  const double span = -std::expm1(-a);  // 1 - e^-a
  const double a_w = std::max(theta_[kT41], 0.0) * h;
  const double w = a_w == a && a >= 1e-3 ? 1.0 / span - 1.0 / a : exponential_mean_weight(a_w);
  const double spool_mean = f[kA][kX4] + (f[kB][kX4] - f[kA][kX4]) * w;
  for (int i = 0; i < kSignals; ++i) {
    // The current is held over the interval: its mean is the one value.
    filter_[i].update(svf_, i == kU      ? currents_ma_[kA]
                            : i == kRoot ? orifice_flow_mean(k, a, span)
                            : i == kX4   ? spool_mean
                                         : mean(i));
  }
  mean_rate_[0].update(svf_, (f[kB][kX2] - f[kA][kX2]) / h);
  mean_rate_[1].update(svf_, (f[kB][kX3] - f[kA][kX3]) / h);
  mean_rate_[2].update(svf_, (f[kB][kX4] - f[kA][kX4]) / h);
  return true;
}

void ThetaIdentifier::learn(const Eigen::Vector4d& phi2, double y2, const Eigen::Vector3d& phi3,
                            double y3, const Eigen::Vector2d& phi4, double y4) noexcept {
  if (!compensating()) {
    row2_.update(phi2, y2);
    row3_.update(phi3, y3);
    row4_.update(phi4, y4);
    return;
  }
  // Each regressor's noise from its sensor's (the orifice regressor's through its slope in x4,
  // about the orifice root), and a mean rate's with its own signal's regressor (x2 in row 2,
  // x3 in row 3, x4 in row 4: each regressor is minus the signal, hence the sign).
  const auto& n = s_.sensor_noise_rms;
  const double slope = flow_gains_[kB].root;
  const RowNoise& r = row_noise_;
  row2_.update(phi2, y2, r.var2, r.cov2);
  row3_.update(phi3, y3,
               Eigen::Vector3d(r.var3_signals[0], r.var3_signals[1],
                               slope * slope * n[3] * n[3] * gains_.orifice),
               r.cov3);
  row4_.update(phi4, y4, r.var4, r.cov4);
}

ThetaIdentifier::RowNoise ThetaIdentifier::row_noise(const std::array<double, 5>& n,
                                                     const NoiseGains& g) {
  const auto var = [&](int i) { return n[i] * n[i] * g.mean; };
  const auto cov = [&](int i) { return -n[i] * n[i] * g.rate_with_mean; };
  RowNoise r;
  r.var2 = {var(0), var(1), var(4), var(2)};
  r.cov2 = {0.0, cov(1), 0.0, 0.0};
  r.var3_signals = {var(1), var(2)};
  r.cov3 = {0.0, cov(2), 0.0};
  r.var4 = {n[3] * n[3] * g.spool_mean, 0.0};
  r.cov4 = {-n[3] * n[3] * g.rate_with_spool_mean, 0.0};
  return r;
}

}  // namespace hil::control
