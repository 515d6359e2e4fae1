#include "multi_axis/kinematics.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace hil::multi_axis {

Matrix3 rotation(double roll, double pitch, double yaw) noexcept {
  const double cr = std::cos(roll), sr = std::sin(roll);
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  Matrix3 r;
  r << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return r;
}

Kinematics::Kinematics(const MultiAxisSettings& s)
    : legs_(static_cast<int>(s.legs.size())), home_origin_(s.body.home_m) {
  home_lengths_.setZero();
  for (int i = 0; i < legs_ && i < kMaxLegs; ++i) {
    base_[i] = s.legs[i].base_m;
    platform_[i] = s.legs[i].platform_m;
  }
  home_lengths_ = lengths(Pose::Zero());
  switch (s.body.freedom) {
    case Freedom::kPlatform:
      free_ = {0, 1, 2, 3, 4, 5};
      break;
    case Freedom::kBeam:
      free_ = {2, 4};
      break;
    case Freedom::kSlider:
      free_ = {2};
      break;
  }
}

Eigen::Vector3d Kinematics::origin(const Pose& pose) const noexcept {
  return home_origin_ + pose.head<3>();
}

LegVector Kinematics::lengths(const Eigen::Vector3d& t, const Matrix3& r) const noexcept {
  LegVector l = LegVector::Zero();
  for (int i = 0; i < legs_; ++i) l[i] = (t + r * platform_[i] - base_[i]).norm();
  return l;
}

LegVector Kinematics::lengths(const Pose& pose) const noexcept {
  return lengths(origin(pose), rotation(pose[3], pose[4], pose[5]));
}

LegJacobian Kinematics::jacobian(const Eigen::Vector3d& t, const Matrix3& r) const noexcept {
  LegJacobian j = LegJacobian::Zero();
  for (int i = 0; i < legs_; ++i) {
    const Eigen::Vector3d arm = r * platform_[i];
    const Eigen::Vector3d leg = t + arm - base_[i];
    const double n = leg.norm();
    const Eigen::Vector3d u = n > 0.0 ? Eigen::Vector3d(leg / n) : Eigen::Vector3d::Zero();
    j.block<1, 3>(i, 0) = u.transpose();
    j.block<1, 3>(i, 3) = arm.cross(u).transpose();
  }
  return j;
}

bool Kinematics::forward(const LegVector& target, Pose& pose, int iterations) const noexcept {
  // Gauss-Newton on the free pose coordinates with fixed-size matrices (the controller's loop
  // calls it): a constrained coordinate's column is zero, its row of the normal equations the
  // identity, so that it stays where it is.
  Eigen::Matrix<double, 6, 6> constrained = Eigen::Matrix<double, 6, 6>::Identity();
  for (const int f : free_) constrained(f, f) = 0.0;
  LegJacobian jac;
  for (int it = 0; it <= iterations; ++it) {
    const LegVector err = lengths(pose) - target;
    if (err.head(legs_).cwiseAbs().maxCoeff() < 1e-12) return true;
    if (it == iterations) break;
    // A numerical Jacobian in pose coordinates: central differences of the closed form are
    // exact to 1e-10 here, and Newton converges in a few steps from a near guess.
    jac.setZero();
    for (const int c : free_) {
      Pose up = pose, down = pose;
      up[c] += 1e-7;
      down[c] -= 1e-7;
      jac.col(c) = (lengths(up) - lengths(down)) / 2e-7;
    }
    const Eigen::Matrix<double, 6, 6> normal = jac.transpose() * jac + constrained;
    const Pose step = normal.partialPivLu().solve(jac.transpose() * err);
    if (!step.allFinite()) return false;
    pose -= step;
  }
  return false;
}

}  // namespace hil::multi_axis
