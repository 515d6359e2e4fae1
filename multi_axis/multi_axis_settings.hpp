#pragma once
// A rig of several valve-controlled cylinders driving one rigid body: the body (its mass,
// inertia, centre of mass, the degrees of freedom its guides leave it), and per actuator its
// attachment points and its cylinder (Table 1's parameters, per-axis overrides) with its end
// stops. Two kinds are configured in config/: a beam on two actuators (heave and pitch) and a
// Stewart platform on six (all six degrees of freedom).
#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

#include "core/expected.hpp"
#include "plant_sim/cylinder_settings.hpp"

namespace hil::multi_axis {

inline constexpr int kMaxLegs = 6;
inline constexpr int kMaxDofs = 6;

/// The body's pose as offsets from its home: x, y, z [m], roll, pitch, yaw [rad] (Z-Y-X Euler
/// angles: R = Rz(yaw) Ry(pitch) Rx(roll)).
using Pose = Eigen::Matrix<double, 6, 1>;
inline constexpr std::array<const char*, 6> kPoseNames = {"x_m",      "y_m",       "z_m",
                                                          "roll_rad", "pitch_rad", "yaw_rad"};

/// What the body's guides leave free: every pose coordinate ("platform"), heave and pitch
/// ("beam"), heave only ("slider": one actuator, the single-axis cylinder's case).
enum class Freedom : std::uint8_t { kPlatform, kBeam, kSlider };

struct BodySettings {
  Freedom freedom = Freedom::kPlatform;
  double mass_kg = 500.0;
  Eigen::Vector3d inertia_kg_m2{50.0, 50.0, 80.0};  ///< principal, about the centre of mass
  /// The centre of mass in the body frame (a payload off the centre moves it).
  Eigen::Vector3d centre_of_mass_m{0.0, 0.0, 0.0};
  double gravity_m_s2 = 9.81;  ///< along -z
  /// The body frame's origin at home, in the world frame.
  Eigen::Vector3d home_m{0.0, 0.0, 1.0};
};

struct LegSettings {
  std::string name;                     ///< "a1" ... : names the axis's signals (position_a1 ...)
  Eigen::Vector3d base_m{0, 0, 0};      ///< the lower joint, world frame
  Eigen::Vector3d platform_m{0, 0, 0};  ///< the upper joint, body frame
  plant::CylinderSettings cylinder;     ///< its k_c and b_c act along the leg
  plant::LimitSettings limits;          ///< end stops about the leg's length at home
};

struct MultiAxisSettings {
  BodySettings body;
  std::vector<LegSettings> legs;

  /// The number of degrees of freedom the body has.
  [[nodiscard]] int dofs() const noexcept {
    return body.freedom == Freedom::kPlatform ? 6 : body.freedom == Freedom::kBeam ? 2 : 1;
  }
  /// @nonrt Rejects a body or legs that cannot work: counts, masses, inertia, coincident
  /// joints, a leg's cylinder; names the key (plant.body.*, plant.legs[i].*).
  [[nodiscard]] Expected<void> validate() const;
};

}  // namespace hil::multi_axis
