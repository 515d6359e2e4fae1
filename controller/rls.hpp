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
#include "controller/warm_jacobi.hpp"

namespace hil::control {

/// @rt The factors of a symmetric a = l diag(d) l' (l unit lower triangular), with 1 / d;
/// false where a pivot d is not positive (a is not positive definite). Written out, without
/// square roots, for the fixed small sizes of theta's rows.
template <int N>
bool ldlt(const Eigen::Matrix<double, N, N>& a, Eigen::Matrix<double, N, N>& l,
          Eigen::Matrix<double, N, 1>& inv_d) noexcept {
  double pivot[N];
  for (int j = 0; j < N; ++j) {
    double ld[N];  // l(j, k) d(k)
    double d = a(j, j);
    for (int k = 0; k < j; ++k) {
      ld[k] = l(j, k) * pivot[k];
      d -= l(j, k) * ld[k];
    }
    if (!(d > 0.0)) return false;
    pivot[j] = d;
    inv_d[j] = 1.0 / d;
    for (int i = j + 1; i < N; ++i) {
      double v = a(i, j);
      for (int k = 0; k < j; ++k) v -= l(i, k) * ld[k];
      l(i, j) = v * inv_d[j];
    }
  }
  return true;
}

/// @rt x of l diag(d) l' x = b, from ldlt().
template <int N>
Eigen::Matrix<double, N, 1> ldlt_solve(const Eigen::Matrix<double, N, N>& l,
                                       const Eigen::Matrix<double, N, 1>& inv_d,
                                       Eigen::Matrix<double, N, 1> b) noexcept {
  for (int i = 0; i < N; ++i) {
    for (int k = 0; k < i; ++k) b[i] -= l(i, k) * b[k];
  }
  for (int i = 0; i < N; ++i) b[i] *= inv_d[i];
  for (int i = N - 1; i >= 0; --i) {
    for (int k = i + 1; k < N; ++k) b[i] -= l(k, i) * b[k];
  }
  return b;
}

/// One RLS estimator of N scaled parameters. @rt for update().
template <int N>
class Rls {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;

  /// @nonrt theta0: initial estimate; scale: typical magnitude of each parameter (> 0).
  void reset(const Vec& theta0, const Vec& scale, const RlsSettings& s) noexcept {
    scale_ = scale;
    eigen_.reset();
    theta_s_ = theta0.cwiseQuotient(scale);
    settings_ = s;
    p_ = Mat::Identity() * s.initial_covariance;
    info_.setZero();
    theta0_s_ = theta_s_;
    prior_weight_ = 1.0 / s.initial_covariance;
    xy_.setZero();
    noise_.setZero();
    noise_y_.setZero();
    samples_ = 0;
    peak_norm_ = 0.0;
  }

  /// @rt One update with regressor phi and measurement y (unscaled); noise_var: the variance
  /// of each regressor's measurement noise, noise_cov: the covariance of each one's noise with
  /// y's (both unscaled), for theta_compensated().
  void update(const Vec& phi, double y, const Vec& noise_var, const Vec& noise_cov) noexcept {
    const Vec x = phi.cwiseProduct(scale_);
    const double norm = x.norm();
    if (!(norm > 0.0)) return;
    const double m = std::max(norm, 1e-3 * std::max(peak_norm_, norm));
    const double w = 1.0 / (m * m);  // the weight update() gives this sample
    const double lambda = settings_.forgetting;
    noise_ = lambda * noise_ + w * noise_var.cwiseProduct(scale_).cwiseProduct(scale_);
    noise_y_ = lambda * noise_y_ + w * noise_cov.cwiseProduct(scale_);
    update_scaled(x, norm, y);
  }

  /// @rt One update with regressor phi and measurement y (unscaled).
  void update(const Vec& phi, double y) noexcept {
    const Vec x = phi.cwiseProduct(scale_);
    const double norm = x.norm();
    if (!(norm > 0.0)) return;  // no information in this sample
    update_scaled(x, norm, y);
  }

  /// @rt The least-squares estimate with the regressors' measurement noise taken out of the
  /// sums (bias-compensated least squares): noisy regressors bias plain least squares toward
  /// zero along the directions the data excite least, by their noise over their excitation.
  /// Along a direction whose information is less than min_snr times what the noise alone puts
  /// there, the data cannot tell the parameters from the noise's bias: the estimate stays at
  /// anchor's (the estimate before) along it; *held counts such directions. The same prior and
  /// weights as update().
  [[nodiscard]] Vec theta_compensated(const Vec& anchor, double min_snr, int* held) noexcept {
    Mat a = info_;
    a.diagonal() += Vec::Constant(prior_weight_) - noise_;
    const Vec b = xy_ + prior_weight_ * theta0_s_ - noise_y_;
    const Vec anchor_s = anchor.cwiseQuotient(scale_);
    // theta = anchor + the full solution's step from it, along the directions the data tell
    // (a direction the noise's share leaves with no information of its own is held too).
    const Vec residual = b - a * anchor_s;
    *held = 0;
    // Where a - (min_snr - 1) diag(noise) is positive definite, every direction d has
    // d'ad > (min_snr - 1) d'Nd: none is held, and the step is a^-1 residual, which two
    // LDL' factorisations give for a fifth of an eigen-decomposition's cost.
    if (min_snr >= 1.0) {
      Mat margin = a, l;
      Vec inv_d;
      margin.diagonal() -= (min_snr - 1.0) * noise_;
      if (ldlt(margin, l, inv_d) && ldlt(a, l, inv_d)) {
        return (anchor_s + ldlt_solve(l, inv_d, residual)).cwiseProduct(scale_);
      }
    }
    // Where one may be, the directions: warm from the last sample's, else from scratch.
    Vec ev;
    Mat v;
    if (!eigen_.compute(a, ev, v)) {
      eigen_.reset();
      const Eigen::SelfAdjointEigenSolver<Mat> es(a);
      if (es.info() != Eigen::Success) return theta();
      ev = es.eigenvalues();
      v = es.eigenvectors();
    }
    Vec told = Vec::Zero();
    for (int i = 0; i < N; ++i) {
      const Vec d = v.col(i);
      const double noise_info = d.dot(noise_.cwiseProduct(d));
      if (ev[i] > 0.0 && ev[i] + noise_info >= min_snr * noise_info) {
        told += d * (d.dot(residual) / ev[i]);
      } else {
        ++*held;
      }
    }
    return (anchor_s + told).cwiseProduct(scale_);
  }
  /// @rt The smallest ratio, over the directions of the information, of the data's information
  /// to the noise's (infinity without noise): how far the worst direction is from held.
  [[nodiscard]] double weakest_snr() const noexcept {
    Mat a = info_;
    a.diagonal() += Vec::Constant(prior_weight_) - noise_;
    const Eigen::SelfAdjointEigenSolver<Mat> es(a);
    double worst = INFINITY;
    for (int i = 0; i < N; ++i) {
      const Vec d = es.eigenvectors().col(i);
      const double noise_info = d.dot(noise_.cwiseProduct(d));
      if (noise_info > 0.0)
        worst = std::min(worst, (es.eigenvalues()[i] + noise_info) / noise_info);
    }
    return worst;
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
  // The update with x = S phi (norm: |x| > 0), scaled by m into x / m.
  void update_scaled(Vec x, double norm, double y) noexcept {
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
      xy_ += x * ys;
    } else {
      info_ = lambda * info_ + x * x.transpose();
      xy_ = lambda * xy_ + x * ys;
      prior_weight_ *= lambda;
    }
    ++samples_;
  }

  Vec scale_ = Vec::Ones();
  Vec theta_s_ = Vec::Zero();
  Mat p_ = Mat::Identity();
  Mat info_ = Mat::Zero();
  Vec xy_ = Vec::Zero();       // sum of x y, as info_
  Vec noise_ = Vec::Zero();    // sum of the scaled regressors' noise variances
  Vec noise_y_ = Vec::Zero();  // sum of their noise's covariance with y's
  Vec theta0_s_ = Vec::Zero();
  double prior_weight_ = 1.0;  // 1 / P0, forgotten as the data are
  RlsSettings settings_{};
  long samples_ = 0;
  double peak_norm_ = 0.0;
  WarmJacobi<N> eigen_;  // theta_compensated()'s directions, from the last ones
};

}  // namespace hil::control
