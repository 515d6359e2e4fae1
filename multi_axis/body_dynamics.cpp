#include "multi_axis/body_dynamics.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <cmath>

namespace hil::multi_axis {

Matrix3 skew(const Eigen::Vector3d& a) noexcept {
  Matrix3 m;
  m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return m;
}

Matrix6 mass_matrix(const BodySettings& b, const Matrix3& rot) noexcept {
  const Eigen::Vector3d r = rot * b.centre_of_mass_m;
  const double m = b.mass_kg;
  const Matrix3 ic = rot * b.inertia_kg_m2.asDiagonal() * rot.transpose();
  // Newton-Euler about O (r: O to the centre of mass):
  //   m a_O - m [r]x alpha   = F   - ...
  //   m [r]x a_O + I_O alpha = M_O - ...,  I_O = I_c + m (r.r 1 - r r^T)
  Matrix6 mm;
  mm.topLeftCorner<3, 3>() = m * Matrix3::Identity();
  mm.topRightCorner<3, 3>() = -m * skew(r);
  mm.bottomLeftCorner<3, 3>() = m * skew(r);
  mm.bottomRightCorner<3, 3>() = ic + m * (r.dot(r) * Matrix3::Identity() - r * r.transpose());
  return mm;
}

Vector6 gravity_wrench(const BodySettings& b, const Matrix3& rot) noexcept {
  const Eigen::Vector3d weight(0.0, 0.0, -b.mass_kg * b.gravity_m_s2);
  Vector6 w;
  w.head<3>() = weight;
  w.tail<3>() = (rot * b.centre_of_mass_m).cross(weight);
  return w;
}

Vector6 velocity_products(const BodySettings& b, const Matrix3& rot,
                          const Eigen::Vector3d& w) noexcept {
  const Eigen::Vector3d r = rot * b.centre_of_mass_m;
  const Matrix3 ic = rot * b.inertia_kg_m2.asDiagonal() * rot.transpose();
  const Eigen::Vector3d centripetal = w.cross(w.cross(r));
  Vector6 c;
  c.head<3>() = b.mass_kg * centripetal;
  c.tail<3>() = w.cross(ic * w) + b.mass_kg * r.cross(centripetal);
  return c;
}

LegSpace leg_space(const Kinematics& k, const BodySettings& b, const Pose& pose) noexcept {
  const Matrix3 rot = rotation(pose[3], pose[4], pose[5]);
  const LegJacobian j = k.jacobian(k.origin(pose), rot);
  const Matrix6 m = mass_matrix(b, rot);
  const Vector6 g = gravity_wrench(b, rot);
  // The free directions only, padded to 6 x 6 with the identity (block-diagonal: the legs'
  // block is the free problem's exactly).
  const auto& free = k.free();
  const int n = static_cast<int>(free.size());
  Matrix6 jf = Matrix6::Identity(), mf = Matrix6::Identity();
  Vector6 gf = Vector6::Zero();
  for (int r = 0; r < n; ++r) {
    gf[r] = g[free[static_cast<std::size_t>(r)]];
    for (int c = 0; c < n; ++c) {
      jf(r, c) = j(r, free[static_cast<std::size_t>(c)]);
      mf(r, c) = m(free[static_cast<std::size_t>(r)], free[static_cast<std::size_t>(c)]);
    }
  }
  LegSpace out;
  const Eigen::PartialPivLU<Matrix6> lu(jf);
  double rows = 1.0;  // the padding's rows are unit rows
  for (int r = 0; r < n; ++r) rows *= jf.row(r).norm();
  out.conditioning = rows > 0.0 ? std::abs(lu.determinant()) / rows : 0.0;
  const Matrix6 jinv = lu.inverse();
  const Matrix6 ml = jinv.transpose() * mf * jinv;
  const Vector6 hold = -(jinv.transpose() * gf);
  out.mass.topLeftCorner(n, n) = ml.topLeftCorner(n, n);
  out.holding_n.head(n) = hold.head(n);
  return out;
}

}  // namespace hil::multi_axis
