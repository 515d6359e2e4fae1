#pragma once
// Recursive least squares, paper Eq. 10, with a forgetting factor, parameter and regressor
// scaling and covariance bounds. Estimates theta of y = phi^T theta with theta = S theta_s,
// S = diag(scale): the estimator works on theta_s ~ 1, and each sample (x = S phi, y) is
// divided by m = max(|x|, 1e-3 of the largest |x| seen), so that P stays well conditioned
// whether theta is 1e-5 or 1e11 and small samples are not blown up to unit size.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <cmath>

#include "controller/identifier_settings.hpp"

namespace hil::control {

/// One RLS estimator of N scaled parameters. @rt for update().
template <int N>
class Rls {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;

  /// @nonrt theta0: initial estimate; scale: typical magnitude of each parameter (> 0).
  void reset(const Vec& theta0, const Vec& scale, const RlsSettings& s) noexcept {
    scale_ = scale;
    theta_s_ = theta0.cwiseQuotient(scale);
    settings_ = s;
    p_ = Mat::Identity() * s.initial_covariance;
    info_.setZero();
    samples_ = 0;
    peak_norm_ = 0.0;
  }

  /// @rt One update with regressor phi and measurement y (unscaled).
  void update(const Vec& phi, double y) noexcept {
    Vec x = phi.cwiseProduct(scale_);
    const double norm = x.norm();
    if (!(norm > 0.0)) return;  // no information in this sample
    peak_norm_ = std::max(peak_norm_, norm);
    const double m = std::max(norm, 1e-3 * peak_norm_);
    x /= m;
    const double ys = y / m;
    const double lambda = settings_.forgetting;
    const Vec px = p_ * x;
    const double denom = lambda + x.dot(px);
    const Vec k = px / denom;
    const double err = ys - x.dot(theta_s_);
    theta_s_ += k * err;
    // Without forgetting the divisions by lambda and the products with it are skipped: they
    // change no bit, and a row of four parameters had sixteen divisions by 1 here.
    if (lambda == 1.0) {
      p_ -= k * px.transpose();
    } else {
      p_ = (p_ - k * px.transpose()) / lambda;
    }
    p_ = 0.5 * (p_ + p_.transpose());  // keep it symmetric against rounding
    const double tr = p_.trace();
    if (tr > settings_.max_trace) p_ *= settings_.max_trace / tr;
    if (lambda == 1.0) {
      info_ += x * x.transpose();
    } else {
      info_ = lambda * info_ + x * x.transpose();
    }
    ++samples_;
  }

  /// @rt Current estimate, unscaled.
  [[nodiscard]] Vec theta() const noexcept { return theta_s_.cwiseProduct(scale_); }
  /// @rt Scaled covariance.
  [[nodiscard]] const Mat& covariance() const noexcept { return p_; }
  /// @rt Condition number of the (scaled, forgetting-weighted) information matrix; infinity
  /// before it has full rank. Fixed-size eigen solver: no heap.
  [[nodiscard]] double condition_number() const noexcept {
    Eigen::SelfAdjointEigenSolver<Mat> es(info_, Eigen::EigenvaluesOnly);
    const Vec ev = es.eigenvalues();
    const double lo = ev.minCoeff(), hi = ev.maxCoeff();
    return lo > 0.0 ? hi / lo : INFINITY;
  }
  /// @rt Updates so far.
  [[nodiscard]] long samples() const noexcept { return samples_; }

 private:
  Vec scale_ = Vec::Ones();
  Vec theta_s_ = Vec::Zero();
  Mat p_ = Mat::Identity();
  Mat info_ = Mat::Zero();
  RlsSettings settings_{};
  long samples_ = 0;
  double peak_norm_ = 0.0;
};

}  // namespace hil::control
