#include "multi_axis/geometry.hpp"

#include <cmath>
#include <numbers>

namespace hil::multi_axis {

StewartGeometry stewart_of(std::span<const double, 5> v) noexcept {
  return {.base_radius_m = v[0],
          .platform_radius_m = v[1],
          .base_spread_deg = v[2],
          .platform_spread_deg = v[3],
          .height_m = v[4]};
}

void set_mass(std::span<const double, 8> v, BodySettings& b) noexcept {
  b.mass_kg = v[0];
  b.inertia_kg_m2 = {v[1], v[2], v[3]};
  b.centre_of_mass_m = {v[4], v[5], v[6]};
  b.gravity_m_s2 = v[7];
}

void apply(const StewartGeometry& g, MultiAxisSettings& s) {
  s.body.freedom = Freedom::kPlatform;
  s.body.home_m = {0.0, 0.0, g.height_m};
  s.legs.clear();
  const double deg = std::numbers::pi / 180.0;
  for (int k = 0; k < 3; ++k) {
    for (int side = 0; side < 2; ++side) {
      const double sign = side == 0 ? -1.0 : 1.0;
      const double b = (120.0 * k + sign * g.base_spread_deg) * deg;
      const double p = (120.0 * k + sign * g.platform_spread_deg) * deg;
      LegSettings l;
      l.name = "a" + std::to_string(2 * k + side + 1);
      l.base_m = {g.base_radius_m * std::cos(b), g.base_radius_m * std::sin(b), 0.0};
      l.platform_m = {g.platform_radius_m * std::cos(p), g.platform_radius_m * std::sin(p), 0.0};
      s.legs.push_back(l);
    }
  }
}

void apply(const BeamGeometry& g, MultiAxisSettings& s) {
  s.body.freedom = Freedom::kBeam;
  s.body.home_m = {0.0, 0.0, g.height_m};
  s.legs.clear();
  for (int side = 0; side < 2; ++side) {
    LegSettings l;
    l.name = side == 0 ? "left" : "right";
    const double x = side == 0 ? -g.half_span_m : g.half_span_m;
    l.base_m = {x, 0.0, 0.0};
    l.platform_m = {x, 0.0, 0.0};
    s.legs.push_back(l);
  }
}

}  // namespace hil::multi_axis
