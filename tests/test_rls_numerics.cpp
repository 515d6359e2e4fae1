// The small dense numerics behind the identifier's bias-compensated estimate: the warm-started
// Jacobi eigen-decomposition against Eigen's, from scratch and from the last basis, on matrices
// as ill-conditioned as theta's rows' information (1e10); the square-root-free LDL' and its
// solve, and its refusal of a matrix that is not positive definite.
#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "controller/rls.hpp"
#include "controller/warm_jacobi.hpp"

using namespace hil::control;

namespace {

// A symmetric 3 x 3 with eigenvalues spread over `decades` decades, in a random basis.
Eigen::Matrix3d spread(std::mt19937_64& rng, double decades) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix3d q =
      Eigen::Matrix3d::NullaryExpr([&](Eigen::Index, Eigen::Index) { return n(rng); });
  q = Eigen::HouseholderQR<Eigen::Matrix3d>(q).householderQ();
  const Eigen::Vector3d ev(1.0, std::pow(10.0, -0.5 * decades), std::pow(10.0, -decades));
  return q * ev.asDiagonal() * q.transpose();
}

// Each eigenvalue of a against the reference's, relative to itself.
double worst_relative(Eigen::Vector3d got, Eigen::Vector3d want) {
  std::sort(got.data(), got.data() + 3);
  std::sort(want.data(), want.data() + 3);
  return ((got - want).cwiseQuotient(want)).cwiseAbs().maxCoeff();
}

}  // namespace

TEST(WarmJacobi, AgreesWithEigenFromScratchAndWarm) {
  std::mt19937_64 rng(7);
  WarmJacobi<3> j;
  Eigen::Matrix3d a = spread(rng, 10.0);
  std::normal_distribution<double> n(0.0, 1.0);
  double worst_ev = 0.0, worst_rebuilt = 0.0, worst_orth = 0.0;
  for (int k = 0; k < 2000; ++k) {
    // The next sample's outer product, as an estimator's information takes it.
    const Eigen::Vector3d x(n(rng), 1e-3 * n(rng), 1e-5 * n(rng));
    a += 1e-4 * x * x.transpose();
    Eigen::Vector3d ev;
    Eigen::Matrix3d v;
    ASSERT_TRUE(j.compute(a, ev, v)) << k;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(a);
    worst_ev = std::max(worst_ev, worst_relative(ev, es.eigenvalues()));
    worst_rebuilt =
        std::max(worst_rebuilt, (v * ev.asDiagonal() * v.transpose() - a).norm() / a.norm());
    worst_orth = std::max(worst_orth, (v.transpose() * v - Eigen::Matrix3d::Identity()).norm());
  }
  std::printf(
      "warm Jacobi against Eigen: eigenvalues %.2g relative, rebuilt %.2g, orthonormal %.2g\n",
      worst_ev, worst_rebuilt, worst_orth);
  // measured: eigenvalues 1.5e-11 relative at 1e10 (the smallest's, where the two solvers'
  // rounding differ most), rebuilt 1.6e-15, orthonormal 1.7e-15; bounds 1e-9, 1e-14, 1e-14
  EXPECT_LT(worst_ev, 1e-9);
  EXPECT_LT(worst_rebuilt, 1e-14);
  EXPECT_LT(worst_orth, 1e-14);
}

TEST(WarmJacobi, ANewMatrixFromScratchToo) {
  std::mt19937_64 rng(11);
  WarmJacobi<3> j;
  for (int k = 0; k < 200; ++k) {  // unrelated matrices one after another: no warm start helps
    const Eigen::Matrix3d a = spread(rng, 6.0);
    Eigen::Vector3d ev;
    Eigen::Matrix3d v;
    ASSERT_TRUE(j.compute(a, ev, v)) << k;
    EXPECT_LT((v * ev.asDiagonal() * v.transpose() - a).norm(), 1e-14) << k;
  }
}

TEST(Ldlt, SolvesAPositiveDefiniteMatrixAndRefusesAnIndefiniteOne) {
  Eigen::Matrix4d a;
  a << 4, 1, 0.5, 0, 1, 3, 0.2, 0.1, 0.5, 0.2, 2, 0.3, 0, 0.1, 0.3, 1;
  Eigen::Matrix4d l;
  Eigen::Vector4d inv_d;
  ASSERT_TRUE(ldlt(a, l, inv_d));
  const Eigen::Vector4d b(1, -2, 3, 0.5);
  EXPECT_LT((a * ldlt_solve(l, inv_d, b) - b).norm(), 1e-14);
  a(3, 3) = -1.0;  // an eigenvalue below zero
  EXPECT_FALSE(ldlt(a, l, inv_d));
}
