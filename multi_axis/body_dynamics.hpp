#pragma once
// The rigid body's equations about its origin O (world frame), shared by the plant's model and
// the laws that use the body's model:
//   M(R) [a_O; alpha] = W + W_g(R) - c(R, omega)
// with M the spatial inertia about O (the centre of mass at R c from O), W_g gravity's wrench
// about O and c the velocity-product terms. Seen from the legs (as many legs as free pose
// coordinates), with the legs' rates L' = J_f nu_f on the free twist directions:
//   M_L = J_f^-T M_f J_f^-1  (the legs' mass matrix), f_g = -J_f^-T W_g,f (the legs' forces
// that hold the body), so that M_L L'' + f_g = f when the velocity products are small.
#include <Eigen/Core>

#include "multi_axis/kinematics.hpp"

namespace hil::multi_axis {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using LegMatrix = Eigen::Matrix<double, kMaxLegs, kMaxLegs>;

/// @rt [a]x.
Matrix3 skew(const Eigen::Vector3d& a) noexcept;
/// @rt The spatial inertia about the body origin at orientation r.
Matrix6 mass_matrix(const BodySettings& b, const Matrix3& r) noexcept;
/// @rt Gravity's wrench about the body origin (force; moment of the weight at the centre of mass).
Vector6 gravity_wrench(const BodySettings& b, const Matrix3& r) noexcept;
/// @rt The velocity-product terms at angular rate omega (world).
Vector6 velocity_products(const BodySettings& b, const Matrix3& r,
                          const Eigen::Vector3d& omega) noexcept;

/// The body seen from its legs at a pose (legs == free pose coordinates).
struct LegSpace {
  LegMatrix mass = LegMatrix::Zero();       ///< M_L, kg (the first legs() rows and columns)
  LegVector holding_n = LegVector::Zero();  ///< f_g, N: each leg's share of the weight
  /// The free-direction Jacobian's Hadamard ratio |det J_f| / prod |row_i| in [0, 1]: 1 with
  /// the legs' lines of action orthogonal, 0 at a singular pose (the legs cannot hold or steer
  /// the body there).
  double conditioning = 0.0;
};

/// @rt The legs' mass matrix and holding forces at a pose (legs() == free().size()).
LegSpace leg_space(const Kinematics& k, const BodySettings& b, const Pose& pose) noexcept;

}  // namespace hil::multi_axis
