#include "multi_axis/multi_axis_settings.hpp"

#include <string>

namespace hil::multi_axis {

Expected<void> MultiAxisSettings::validate() const {
  const int n = static_cast<int>(legs.size());
  const int want = body.freedom == Freedom::kPlatform ? 6 : body.freedom == Freedom::kBeam ? 2 : 1;
  if (n < 1 || n > kMaxLegs) {
    return fail("plant.legs: " + std::to_string(n) + " actuators; 1 to " +
                std::to_string(kMaxLegs));
  }
  if (n < want) {
    return fail("plant.legs: " + std::to_string(n) + " actuators for a body of " +
                std::to_string(want) + " degrees of freedom (one valve and actuator for each)");
  }
  Checks c("plant.body");
  c.above("mass_kg", body.mass_kg, 0.0).range("gravity_m_s2", body.gravity_m_s2, 0.0, 100.0);
  c.that(body.inertia_kg_m2.minCoeff() > 0.0, "inertia_kg_m2", "three moments > 0");
  c.that(body.centre_of_mass_m.allFinite() && body.home_m.allFinite(), "centre_of_mass_m",
         "finite coordinates");
  if (auto ok = c.result(); !ok) return ok;
  for (int i = 0; i < n; ++i) {
    const LegSettings& l = legs[static_cast<std::size_t>(i)];
    if (l.name.empty()) {
      return fail("plant.legs[" + std::to_string(i) + "]: no name (it names the axis's signals)");
    }
    const std::string key = "plant.legs." + l.name;
    // It ends the leg's signal names (position_<leg>): letters and digits, no underscore.
    for (const char ch : l.name) {
      if (!((ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9'))) {
        return fail(key + ": a leg's name is lower-case letters and digits");
      }
    }
    for (int j = 0; j < i; ++j) {
      if (legs[static_cast<std::size_t>(j)].name == l.name) {
        return fail(key + ": the name '" + l.name + "' twice");
      }
    }
    const double home_length = (body.home_m + l.platform_m - l.base_m).norm();
    if (!(home_length > 1e-3)) {
      return fail(key + ": its joints coincide at home (a leg of length " +
                  std::to_string(home_length) + " m)");
    }
    // The cylinder's own checks name plant.<key>: here it is this leg's.
    const auto leg_key = [&](std::string m) {
      for (std::size_t at = m.find("'plant."); at != std::string::npos;
           at = m.find("'plant.", at + key.size())) {
        m.replace(at + 1, 6, key + ".");
      }
      return m;
    };
    if (auto ok = l.cylinder.validate(); !ok) return fail(leg_key(ok.error().message));
    if (auto ok = l.limits.validate(); !ok) return fail(leg_key(ok.error().message));
  }
  return {};
}

}  // namespace hil::multi_axis
