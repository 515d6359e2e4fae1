#include "multi_axis/multi_axis_model.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>

#include "multi_axis/body_dynamics.hpp"

namespace hil::multi_axis {

MultiAxisModel::MultiAxisModel(const MultiAxisSettings& s) : s_(s), kin_(s) {
  area_m2_.setZero();
  spring_n_m_.setZero();
  damper_n_s_m_.setZero();
  for (int i = 0; i < kin_.legs(); ++i) {
    const auto& c = s.legs[static_cast<std::size_t>(i)].cylinder;
    theta_[static_cast<std::size_t>(i)] = c.theta();
    area_m2_[i] = c.piston_area_m2();
    spring_n_m_[i] = c.spring_stiffness_n_per_m;
    damper_n_s_m_[i] = c.damping_n_s_per_m;
  }
  select_.setZero();
  for (const int f : kin_.free()) select_(f, f) = 1.0;
}

Expected<MultiAxisModel> MultiAxisModel::create(const MultiAxisSettings& s) {
  if (auto ok = s.validate(); !ok) return ok.error();
  return MultiAxisModel(s);
}

Matrix3 MultiAxisModel::orientation(const State& x) const noexcept {
  Eigen::Quaterniond q(x[3], x[4], x[5], x[6]);
  return q.normalized().toRotationMatrix();
}

LegSignals MultiAxisModel::legs(const State& x) const noexcept {
  const Eigen::Vector3d t = x.head<3>();
  const Matrix3 r = orientation(x);
  LegSignals l;
  l.length_m = kin_.lengths(t, r);
  l.rate_m_s = kin_.jacobian(t, r) * x.segment<6>(kTwist);
  l.load_pressure_pa = x.segment<kMaxLegs>(kPressure);
  l.spool_m = x.segment<kMaxLegs>(kSpool);
  l.force_n = leg_forces(x, l);
  return l;
}

LegVector MultiAxisModel::leg_forces(const State& x, const LegSignals& l) const noexcept {
  (void)x;
  LegVector f = LegVector::Zero();
  const LegVector& home = kin_.home_lengths();
  for (int i = 0; i < kin_.legs(); ++i) {
    const double stretch = l.length_m[i] - home[i];
    f[i] = area_m2_[i] * l.load_pressure_pa[i] - damper_n_s_m_[i] * l.rate_m_s[i] -
           spring_n_m_[i] * stretch;
    const auto& lim = s_.legs[static_cast<std::size_t>(i)].limits;
    if (lim.end_stops) {
      // The stroke is centred on the leg's length at home; the contact only pushes back.
      const double half = 0.5 * lim.stroke_m;
      const double pen = stretch > half ? stretch - half : (stretch < -half ? stretch + half : 0.0);
      if (pen != 0.0) {
        double c = -lim.stop_stiffness_n_per_m * pen - lim.stop_damping_n_s_per_m * l.rate_m_s[i];
        if (c * pen > 0.0) c = 0.0;
        f[i] += c;
      }
    }
  }
  return f;
}

Vector6 MultiAxisModel::accelerations(const State& x, const Vector6& wrench) const noexcept {
  const Matrix3 rot = orientation(x);
  const Matrix6 mm = mass_matrix(s_.body, rot);
  const Vector6 rhs = wrench - velocity_products(s_.body, rot, x.segment<3>(kTwist + 3));
  // The guides: the constrained directions' accelerations are zero, their rows the identity
  // (the guides' reactions take the rest of the wrench).
  const Matrix6 p = select_;
  const Matrix6 q = Matrix6::Identity() - p;
  const Matrix6 projected = p * mm * p + q;
  return projected.partialPivLu().solve(p * rhs);
}

State MultiAxisModel::derivative(const State& x, const LegVector& u_ma) const noexcept {
  const LegSignals l = legs(x);
  const Eigen::Vector3d t = x.head<3>();
  const Matrix3 rot = orientation(x);
  const LegJacobian j = kin_.jacobian(t, rot);
  const Vector6 wrench = j.transpose() * l.force_n + gravity_wrench(s_.body, rot);
  State dx = State::Zero();
  const Vector6 twist = select_ * x.segment<6>(kTwist);
  dx.head<3>() = twist.head<3>();
  // q' = 1/2 [0, w] q, w in the world frame.
  const Eigen::Quaterniond q(x[3], x[4], x[5], x[6]);
  const Eigen::Quaterniond wq(0.0, twist[3], twist[4], twist[5]);
  const Eigen::Quaterniond dq = wq * q;
  dx[3] = 0.5 * dq.w();
  dx[4] = 0.5 * dq.x();
  dx[5] = 0.5 * dq.y();
  dx[6] = 0.5 * dq.z();
  dx.segment<6>(kTwist) = accelerations(x, wrench);
  for (int i = 0; i < kin_.legs(); ++i) {
    const Theta& th = theta_[static_cast<std::size_t>(i)];
    const auto& c = s_.legs[static_cast<std::size_t>(i)].cylinder;
    const auto& lim = s_.legs[static_cast<std::size_t>(i)].limits;
    const double p = l.load_pressure_pa[i], xv = l.spool_m[i];
    const double sign_gain = lim.pressure_limit ? lim.sign_gain_per_m : c.tanh_gain_per_m;
    const double dp = c.supply_pressure_pa - std::tanh(sign_gain * xv) * p;
    const double root =
        lim.pressure_limit ? std::copysign(std::sqrt(std::abs(dp)), dp) : std::sqrt(std::abs(dp));
    dx[kPressure + i] = -th[kT31] * l.rate_m_s[i] - th[kT32] * p + th[kT33] * root * xv;
    dx[kSpool + i] = -th[kT41] * xv + th[kT42] * u_ma[i];
  }
  return dx;
}

void MultiAxisModel::normalize(State& x) noexcept {
  const double n = x.segment<4>(3).norm();
  if (n > 0.0) x.segment<4>(3) /= n;
}

Pose MultiAxisModel::pose(const State& x) const noexcept {
  const Matrix3 r = orientation(x);
  Pose p;
  p.head<3>() = x.head<3>() - s_.body.home_m;
  p[4] = -std::asin(std::clamp(r(2, 0), -1.0, 1.0));
  p[3] = std::atan2(r(2, 1), r(2, 2));
  p[5] = std::atan2(r(1, 0), r(0, 0));
  return p;
}

Pose MultiAxisModel::twist(const State& x) const noexcept { return select_ * x.segment<6>(kTwist); }

bool MultiAxisModel::held_at(const Pose& pose, State& x, LegVector* holding_ma) const {
  x.setZero();
  x.head<3>() = kin_.origin(pose);
  const Eigen::Quaterniond q(rotation(pose[3], pose[4], pose[5]));
  x[3] = q.w();
  x[4] = q.x();
  x[5] = q.y();
  x[6] = q.z();
  const Matrix3 rot = orientation(x);
  const LegJacobian j = kin_.jacobian(x.head<3>(), rot);
  const Vector6 w = gravity_wrench(s_.body, rot);
  // The free directions' statics: S^T J^T f = -S^T W_g.
  const int n = static_cast<int>(kin_.free().size()), legs = kin_.legs();
  Eigen::MatrixXd a(n, legs);
  Eigen::VectorXd b(n);
  for (int r = 0; r < n; ++r) {
    const int d = kin_.free()[static_cast<std::size_t>(r)];
    a.row(r) = j.col(d).head(legs).transpose();
    b[r] = -w[d];
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const auto& sv = svd.singularValues();
  if (sv.size() == 0 || sv[sv.size() - 1] < 1e-6 * sv[0]) return false;
  const Eigen::VectorXd f = svd.solve(b);
  const LegVector length = kin_.lengths(x.head<3>(), rot);
  for (int i = 0; i < legs; ++i) {
    const auto& c = s_.legs[static_cast<std::size_t>(i)].cylinder;
    const Theta& th = theta_[static_cast<std::size_t>(i)];
    const double p = (f[i] + spring_n_m_[i] * (length[i] - kin_.home_lengths()[i])) / area_m2_[i];
    double xv = 0.0;
    for (int k = 0; k < 50; ++k) {  // the root depends only weakly on x_v: a contraction
      xv = th[kT32] * p /
           (th[kT33] *
            std::sqrt(std::abs(c.supply_pressure_pa - std::tanh(c.tanh_gain_per_m * xv) * p)));
    }
    x[kPressure + i] = p;
    x[kSpool + i] = xv;
    if (holding_ma != nullptr) (*holding_ma)[i] = th[kT41] * xv / th[kT42];
  }
  return true;
}

double MultiAxisModel::energy(const State& x) const {
  const Matrix3 rot = orientation(x);
  const Eigen::Vector3d r = rot * s_.body.centre_of_mass_m;
  const Vector6 tw = select_ * x.segment<6>(kTwist);
  const Eigen::Vector3d v = tw.head<3>(), w = tw.tail<3>();
  const Matrix3 ic = rot * s_.body.inertia_kg_m2.asDiagonal() * rot.transpose();
  const double m = s_.body.mass_kg;
  double e = 0.5 * m * (v + w.cross(r)).squaredNorm() + 0.5 * w.dot(ic * w) +
             m * s_.body.gravity_m_s2 * (x[2] + r.z());
  const LegSignals l = legs(x);
  for (int i = 0; i < kin_.legs(); ++i) {
    const auto& c = s_.legs[static_cast<std::size_t>(i)].cylinder;
    const double stretch = l.length_m[i] - kin_.home_lengths()[i];
    e += 0.5 * spring_n_m_[i] * stretch * stretch + c.total_volume_m3 * l.load_pressure_pa[i] *
                                                        l.load_pressure_pa[i] /
                                                        (8.0 * c.bulk_modulus_pa);
  }
  return e;
}

}  // namespace hil::multi_axis
