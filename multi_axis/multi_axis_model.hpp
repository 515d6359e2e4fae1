#pragma once
// Several valve-controlled cylinders (Eq. 1-6 each: its spool, its load pressure) driving one
// rigid body (Newton-Euler about the body origin, its centre of mass anywhere, the guides'
// constraints by projection onto the free directions). The legs' lengths and rates come from
// the body's pose and twist (inverse kinematics), their forces
//   f_i = A_i p_Li - b_i L'_i - k_i (L_i - L0_i) (+ an end stop's)
// reach the body through the Jacobian's transpose, and each leg's rate feeds its chamber's
// pressure equation as the single cylinder's velocity does:
//   p_Li' = -th31 L'_i - th32 p_Li + th33 sqrt(|p_s - tanh(k_a x_vi) p_Li|) x_vi
//   x_vi' = -th41 x_vi + th42 u_i
// With one vertical leg on a slider without gravity it is the single-axis cylinder exactly.
#include <Eigen/Core>

#include <array>

#include "multi_axis/kinematics.hpp"

namespace hil::multi_axis {

/// origin t (3, world), orientation quaternion (4: w x y z), twist [v; omega] (6, world),
/// load pressures (kMaxLegs), spools (kMaxLegs).
inline constexpr int kStateSize = 3 + 4 + 6 + 2 * kMaxLegs;
using State = Eigen::Matrix<double, kStateSize, 1>;
inline constexpr int kTwist = 7, kPressure = 13, kSpool = 13 + kMaxLegs;

/// What the legs measure, per leg (the single cylinder's four signals each).
struct LegSignals {
  LegVector length_m, rate_m_s, load_pressure_pa, spool_m, force_n;
};

class MultiAxisModel {
 public:
  /// @nonrt Rejects settings that cannot work (MultiAxisSettings::validate).
  static Expected<MultiAxisModel> create(const MultiAxisSettings& s);

  /// @rt Pure: the state's derivative under the valve currents u (per leg, mA).
  [[nodiscard]] State derivative(const State& x, const LegVector& u_ma) const noexcept;
  /// @rt The legs' signals in a state.
  [[nodiscard]] LegSignals legs(const State& x) const noexcept;
  /// @rt The body's pose (offsets from home; Euler angles from the quaternion) and its rates
  /// (d/dt of the offsets; omega, world).
  [[nodiscard]] Pose pose(const State& x) const noexcept;
  [[nodiscard]] Pose twist(const State& x) const noexcept;
  /// @rt Keeps the quaternion a unit one (after an integration step).
  static void normalize(State& x) noexcept;

  /// @nonrt The state at rest at a pose with the load pressures that hold the body there
  /// against gravity (statics: J^T f = -W_g on the free directions) and the spools' openings
  /// that feed each chamber's leakage; holding_ma gets the valve currents that keep them.
  /// False if the pose is singular (the legs cannot hold it).
  bool held_at(const Pose& pose, State& x, LegVector* holding_ma) const;
  /// @nonrt The mechanical and hydraulic energy: kinetic, gravity's, the legs' springs' and
  /// the oil's compression (V_t p_L^2 / 8 beta each): conserved with damping, leakage and the
  /// valves closed.
  [[nodiscard]] double energy(const State& x) const;

  [[nodiscard]] const Kinematics& kinematics() const noexcept { return kin_; }
  [[nodiscard]] const MultiAxisSettings& settings() const noexcept { return s_; }
  [[nodiscard]] int legs() const noexcept { return kin_.legs(); }
  /// The legs' force in a state (the wrench's source), N.
  [[nodiscard]] LegVector leg_forces(const State& x, const LegSignals& l) const noexcept;

 private:
  explicit MultiAxisModel(const MultiAxisSettings& s);
  /// The body's accelerations [a; alpha] under a wrench about its origin (free directions).
  [[nodiscard]] Eigen::Matrix<double, 6, 1> accelerations(
      const State& x, const Eigen::Matrix<double, 6, 1>& wrench) const noexcept;
  [[nodiscard]] Matrix3 orientation(const State& x) const noexcept;

  MultiAxisSettings s_;
  Kinematics kin_;
  std::array<Theta, kMaxLegs> theta_{};
  LegVector area_m2_, spring_n_m_, damper_n_s_m_;
  Eigen::Matrix<double, 6, 6> select_;  ///< projector onto the free twist directions
};

}  // namespace hil::multi_axis
