#pragma once
// The actuators' geometry: a pose's rotation, the legs' lengths (inverse kinematics, closed
// form), the map from the body's twist to the legs' extension rates (its rows are the legs'
// unit vectors and moment arms: the Jacobian whose transpose takes leg forces to the body's
// wrench), and the forward kinematics (legs' lengths to pose, by Newton's method).
#include <Eigen/Core>

#include <vector>

#include "multi_axis/multi_axis_settings.hpp"

namespace hil::multi_axis {

using Matrix3 = Eigen::Matrix3d;
using LegVector = Eigen::Matrix<double, kMaxLegs, 1>;
/// Rows: legs; columns: the twist [v (world, of the body origin); omega (world)].
using LegJacobian = Eigen::Matrix<double, kMaxLegs, 6>;

/// @rt R = Rz(yaw) Ry(pitch) Rx(roll).
Matrix3 rotation(double roll, double pitch, double yaw) noexcept;

class Kinematics {
 public:
  explicit Kinematics(const MultiAxisSettings& s);

  [[nodiscard]] int legs() const noexcept { return legs_; }
  /// @rt Each leg's length at the body origin t (world) and rotation R.
  [[nodiscard]] LegVector lengths(const Eigen::Vector3d& t, const Matrix3& r) const noexcept;
  /// @rt The same at a pose.
  [[nodiscard]] LegVector lengths(const Pose& pose) const noexcept;
  /// @rt Leg rates = J [v; omega]; J^T f is the legs' wrench about the body origin.
  [[nodiscard]] LegJacobian jacobian(const Eigen::Vector3d& t, const Matrix3& r) const noexcept;
  /// @rt The pose whose legs have these lengths, from the guess in `pose` (Gauss-Newton on
  /// the free pose coordinates); false if it does not converge to 1e-12 m in `iterations`.
  bool forward(const LegVector& lengths, Pose& pose, int iterations = 50) const noexcept;
  /// The legs' lengths at home (their springs' free lengths, the strokes' centres).
  [[nodiscard]] const LegVector& home_lengths() const noexcept { return home_lengths_; }
  /// The pose coordinates the body's guides leave free (indices into Pose), in order.
  [[nodiscard]] const std::vector<int>& free() const noexcept { return free_; }
  /// @rt The world position of the body origin at a pose.
  [[nodiscard]] Eigen::Vector3d origin(const Pose& pose) const noexcept;

 private:
  int legs_;
  Eigen::Vector3d home_origin_;
  std::array<Eigen::Vector3d, kMaxLegs> base_{}, platform_{};
  LegVector home_lengths_;
  std::vector<int> free_;
};

}  // namespace hil::multi_axis
