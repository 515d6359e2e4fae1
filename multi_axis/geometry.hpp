#pragma once
// The attachment geometries the rig configures by a few numbers (plant.geometry, and a law's
// view of the same rig): a 6-6 Stewart platform (joints in pairs on two circles) and a beam on
// two vertical actuators. The plant and the laws build their legs from the same numbers.
#include <span>
#include <string>

#include "multi_axis/multi_axis_settings.hpp"

namespace hil::multi_axis {

/// A 6-6 Stewart platform: base joints on a circle of base_radius_m at 120 k -+
/// base_spread_deg, platform joints on a circle of platform_radius_m at 120 k -+
/// platform_spread_deg (k = 0, 1, 2), the platform's origin height_m above the base's. Legs
/// a1..a6 (a1 at -spread of k = 0, a2 at +spread, ...).
struct StewartGeometry {
  double base_radius_m = 1.0;
  double platform_radius_m = 0.5;
  double base_spread_deg = 15.0;
  double platform_spread_deg = 45.0;
  double height_m = 1.0;
};

/// A rigid beam on two vertical actuators at x = -+ half_span_m (legs "left", "right"), its
/// origin height_m above the actuators' base joints: heave (z) and pitch.
struct BeamGeometry {
  double half_span_m = 0.6;
  double height_m = 0.8;
};

/// A Stewart geometry from its five numbers in StewartGeometry's order (an FMU's parameters,
/// a law's keys).
[[nodiscard]] StewartGeometry stewart_of(std::span<const double, 5> v) noexcept;
/// A body's mass and inertia from eight numbers: mass_kg, inertia x y z, centre of mass x y z,
/// gravity (its freedom and home are the geometry's: apply()).
void set_mass(std::span<const double, 8> v, BodySettings& b) noexcept;

/// @nonrt The platform's legs (their joints; cylinders and limits left at their defaults) and
/// the body's freedom and home.
void apply(const StewartGeometry& g, MultiAxisSettings& s);
void apply(const BeamGeometry& g, MultiAxisSettings& s);

}  // namespace hil::multi_axis
