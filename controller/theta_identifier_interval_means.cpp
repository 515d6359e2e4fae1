// The identifier's interval means (DerivativeMethod::kIntervalMeans, docs/identification.md):
// the exact discrete pairing of each sample interval's mean derivative with the regressors'
// mean over it, and what the sensors' noise does to both.
#include <algorithm>
#include <cmath>

#include "controller/theta_identifier.hpp"

namespace hil::control {

ThetaIdentifier::NoiseGains ThetaIdentifier::noise_gains(const SvfCoefficients& c, double dt_s,
                                                          double lambda_rad_per_s) {
  // A unit impulse on one sample enters the four stencils that hold it, with the weights of
  // each use, and then the filter's impulse response: run it to where it has died out.
  const std::array<double, 4> mean = {-1.0 / 24, 13.0 / 24, 13.0 / 24, -1.0 / 24};
  const std::array<double, 4> orifice = {0.0, 0.5, 0.5, 0.0};
  const std::array<double, 4> rate = {0.0, 1.0 / dt_s, -1.0 / dt_s, 0.0};  // (x_k-1 - x_k-2)/h
  StateVariableFilter fm, fo, fr;
  NoiseGains g;
  const long n = 4 + std::lround(40.0 / (lambda_rad_per_s * dt_s));  // e^-40 of it left
  for (long k = 0; k < n; ++k) {
    // Stencil k holds the sample as its entry 3 - k (the newest first).
    const int j = 3 - static_cast<int>(k);
    fm.update(c, j >= 0 ? mean[j] : 0.0);
    fo.update(c, j >= 0 ? orifice[j] : 0.0);
    fr.update(c, j >= 0 ? rate[j] : 0.0);
    g.mean += fm.value() * fm.value();
    g.orifice += fo.value() * fo.value();
    g.rate_with_mean += fr.value() * fm.value();
  }
  return g;
}

double ThetaIdentifier::orifice_flow_mean() const noexcept {
  // sqrt(|p_s - tanh(k_a x4) x3|) x4 over the interval [t_k-2, t_k-1] (stencil 1 to 2). The
  // spool answers the held current as a first-order lag, so inside the interval x4 is an
  // exponential through its two samples (rate theta41, the estimate: well known), with kinks at
  // the samples where the current steps: a polynomial rule across them is off by 2e-5, which
  // row 3's near-cancelling flows amplify into a percent of theta31..33. x3, smooth, by cubic
  // Hermite with central slopes. Three-point Gauss-Legendre.
  const auto& f = stencil_;
  const double h = s_.dt_s;
  const double a = std::max(theta_[kT41], 1e-9) * h;
  const double x4a = f[1][kX4], x4b = f[2][kX4];
  const double x3a = f[1][kX3], x3b = f[2][kX3];
  const double m3a = 0.5 * (f[2][kX3] - f[0][kX3]), m3b = 0.5 * (f[3][kX3] - f[1][kX3]);
  static constexpr double kNode[3] = {0.5 - 0.3872983346207417, 0.5, 0.5 + 0.3872983346207417};
  static constexpr double kWeight[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
  const double span = -std::expm1(-a);  // 1 - e^-a
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double tau = kNode[i];
    const double x4 = x4a + (x4b - x4a) * (-std::expm1(-a * tau)) / span;
    const double t2 = tau * tau, t3 = t2 * tau;
    const double x3 = (2 * t3 - 3 * t2 + 1) * x3a + (t3 - 2 * t2 + tau) * m3a +
                      (-2 * t3 + 3 * t2) * x3b + (t3 - t2) * m3b;
    sum += kWeight[i] * s_.valve.orifice_root(x3, x4) * x4;
  }
  return sum;
}

bool ThetaIdentifier::interval_means(const Measurement& m, double u_prev_ma) noexcept {
  // The stencil of samples k-3..k around the interval [t_k-2, t_k-1]; its current is the one
  // told with sample k-1 (held over [t_k-2, t_k-1]).
  for (int j = 0; j < 3; ++j) stencil_[j] = stencil_[j + 1];
  stencil_[3] = inputs(m, u_prev_ma);
  interval_ma_[0] = interval_ma_[1];
  interval_ma_[1] = u_prev_ma;
  stencil_n_ = std::min(stencil_n_ + 1, 4);
  if (stencil_n_ < 4) return false;
  const auto& f = stencil_;
  // The interval's mean of a smooth signal from the four samples around it: exact for cubics.
  const auto mean = [&](int i) {
    return (-f[0][i] + 13.0 * f[1][i] + 13.0 * f[2][i] - f[3][i]) / 24.0;
  };
  for (int i = 0; i < kSignals; ++i) {
    // The current is held over the interval: its mean is the one value.
    filter_[i].update(svf_, i == kU   ? interval_ma_[0]
                            : i == kRoot ? orifice_flow_mean()
                                         : mean(i));
  }
  const double h = s_.dt_s;
  mean_rate_[0].update(svf_, (f[2][kX2] - f[1][kX2]) / h);
  mean_rate_[1].update(svf_, (f[2][kX3] - f[1][kX3]) / h);
  mean_rate_[2].update(svf_, (f[2][kX4] - f[1][kX4]) / h);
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
  const auto var = [&](int i) { return n[i] * n[i] * gains_.mean; };
  const auto cov = [&](int i) { return -n[i] * n[i] * gains_.rate_with_mean; };
  const double slope = s_.valve.orifice_root(stencil_[2][kX3], stencil_[2][kX4]);
  row2_.update(phi2, y2, Eigen::Vector4d(var(0), var(1), var(4), var(2)),
               Eigen::Vector4d(0.0, cov(1), 0.0, 0.0));
  row3_.update(phi3, y3, Eigen::Vector3d(var(1), var(2), slope * slope * n[3] * n[3] * gains_.orifice),
               Eigen::Vector3d(0.0, cov(2), 0.0));
  row4_.update(phi4, y4, Eigen::Vector2d(var(3), 0.0), Eigen::Vector2d(cov(3), 0.0));
}

}  // namespace hil::control
