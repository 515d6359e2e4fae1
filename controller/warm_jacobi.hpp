#pragma once
// The eigen-decomposition of a small symmetric matrix by cyclic Jacobi rotations, started from
// the eigenvectors of the matrix it decomposed before. An estimator's information matrix moves
// by one sample's outer product between calls: in the last basis it is all but diagonal, and a
// sweep or two of rotations finish it, where a decomposition from scratch (tridiagonalisation
// and QR steps) costs several times more. Jacobi's test, |b_pq| <= eps sqrt(|b_pp b_qq|), also
// keeps the small eigenvalues of an ill-conditioned matrix to their own relative precision.
#include <Eigen/Core>

#include <cmath>
#include <limits>

namespace hil::control {

/// @rt Fixed sizes, no heap.
template <int N>
class WarmJacobi {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;

  /// @rt a = v diag(ev) v' (v orthonormal, in no particular order); false if the rotations
  /// did not converge within kMaxSweeps (the caller decomposes from scratch, and reset()s).
  bool compute(const Mat& a, Vec& ev, Mat& v) noexcept {
    orthonormalize();
    Mat b = basis_.transpose() * a * basis_;
    b = 0.5 * (b + b.transpose());
    v = basis_;
    constexpr double kEps = std::numeric_limits<double>::epsilon();
    for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
      bool rotated = false;
      for (int p = 0; p < N - 1; ++p) {
        for (int q = p + 1; q < N; ++q) {
          const double bpq = b(p, q);
          if (!(std::abs(bpq) > kEps * std::sqrt(std::abs(b(p, p) * b(q, q))))) continue;
          rotated = true;
          // The rotation that zeroes b(p, q): tan of its angle t, the smaller root.
          const double theta = (b(q, q) - b(p, p)) / (2.0 * bpq);
          const double at = std::abs(theta);
          const double t =
              std::copysign(at > 1e150 ? 0.5 / at : 1.0 / (at + std::sqrt(at * at + 1.0)), theta);
          const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
          b(p, p) -= t * bpq;
          b(q, q) += t * bpq;
          b(p, q) = b(q, p) = 0.0;
          for (int r = 0; r < N; ++r) {
            if (r != p && r != q) {
              const double brp = b(r, p), brq = b(r, q);
              b(r, p) = b(p, r) = c * brp - s * brq;
              b(r, q) = b(q, r) = s * brp + c * brq;
            }
            const double vrp = v(r, p), vrq = v(r, q);
            v(r, p) = c * vrp - s * vrq;
            v(r, q) = s * vrp + c * vrq;
          }
        }
      }
      if (!rotated) {
        ev = b.diagonal();
        basis_ = v;
        return true;
      }
    }
    return false;
  }
  /// @rt Starts the next decomposition from the identity.
  void reset() noexcept { basis_.setIdentity(); }

 private:
  static constexpr int kMaxSweeps = 12;
  // Rotations keep the basis orthonormal only to rounding: made exact again before each use.
  void orthonormalize() noexcept {
    for (int j = 0; j < N; ++j) {
      for (int k = 0; k < j; ++k) basis_.col(j) -= basis_.col(k).dot(basis_.col(j)) * basis_.col(k);
      const double n = basis_.col(j).norm();
      if (!(n > 1e-8)) {
        basis_.setIdentity();
        return;
      }
      basis_.col(j) /= n;
    }
  }
  Mat basis_ = Mat::Identity();
};

}  // namespace hil::control
