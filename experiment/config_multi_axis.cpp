// [plant] with model = "multi_axis" (experiment/config_sections.hpp): the body, its geometry,
// every leg's cylinder (the [plant] keys, Table 1's by default) and end stops ([plant.limits]),
// and per leg overrides ([plant.legs.<name>]: any cylinder key, its joints, its limits), so
// that a parameter spread across axes is one key each (--set plant.legs.a3.bulk_modulus_pa=..).
#include "experiment/config_sections.hpp"
#include "multi_axis/geometry.hpp"
#include "multi_axis/multi_axis_plant.hpp"

namespace hil::rig {
namespace {

Eigen::Vector3d vector3(Section& s, const std::string& k, const Eigen::Vector3d& initial) {
  std::vector<double> v{initial.x(), initial.y(), initial.z()};
  s.get_numbers(k, v, 3);
  return {v[0], v[1], v[2]};
}

void read_body(Section b, multi_axis::BodySettings& body) {
  b.get("mass_kg", body.mass_kg);
  body.inertia_kg_m2 = vector3(b, "inertia_kg_m2", body.inertia_kg_m2);
  body.centre_of_mass_m = vector3(b, "centre_of_mass_m", body.centre_of_mass_m);
  b.get("gravity_m_s2", body.gravity_m_s2);
  b.finish();
}

void read_geometry(Section g, multi_axis::MultiAxisSettings& s) {
  std::string kind = "stewart";
  g.get("kind", kind);
  if (kind == "stewart") {
    multi_axis::StewartGeometry st;
    g.get("base_radius_m", st.base_radius_m);
    g.get("platform_radius_m", st.platform_radius_m);
    g.get("base_spread_deg", st.base_spread_deg);
    g.get("platform_spread_deg", st.platform_spread_deg);
    g.get("height_m", st.height_m);
    apply(st, s);
  } else if (kind == "beam") {
    multi_axis::BeamGeometry bm;
    g.get("half_span_m", bm.half_span_m);
    g.get("height_m", bm.height_m);
    apply(bm, s);
  } else {
    g.error("kind", "'" + kind + "' is not one of stewart, beam");
  }
  g.finish();
}

}  // namespace

void read_multi_axis(Section& p, PlantSettings& plant) {
  auto& ma = plant.multi_axis;
  read_geometry(p.sub("geometry"), ma);
  read_body(p.sub("body"), ma.body);
  std::vector<double> pose(plant.start_pose.data(), plant.start_pose.data() + 6);
  p.get_numbers("start_pose", pose, 6);
  for (int i = 0; i < 6; ++i) plant.start_pose[i] = pose[static_cast<std::size_t>(i)];
  if (p.has("initial_position_m")) {
    p.error("initial_position_m", "a multi-axis plant starts at plant.start_pose");
  }
  if (p.has("changes")) p.error("changes", "not available for a multi-axis plant");
  // Every leg starts from [plant]'s cylinder and [plant.limits]; then its own table.
  for (auto& leg : ma.legs) {
    leg.cylinder = plant.params;
    leg.limits = plant.limits;
  }
  Section legs = p.sub("legs");
  for (auto& leg : ma.legs) {
    if (!legs.has(leg.name)) continue;
    Section l = legs.sub(leg.name);
    read_params(l, leg.cylinder);
    leg.base_m = vector3(l, "base_m", leg.base_m);
    leg.platform_m = vector3(l, "platform_m", leg.platform_m);
    if (l.has("limits")) read_limits(l.sub("limits"), leg.limits);
    l.finish();
  }
  for (const std::string& k : legs.unread()) {
    std::string names;
    for (const auto& leg : ma.legs) names += (names.empty() ? "" : ", ") + leg.name;
    legs.error(k, "no leg '" + k + "' in this geometry (its legs: " + names + ")");
  }
  // The body and the pose checked here, before anything starts: a geometry that cannot hold
  // the start pose (singular) or cannot reach it (a leg beyond its stroke) names its key.
  if (auto ok = ma.validate(); !ok) throw ConfigError(p.file() + ": " + ok.error().message);
  auto probe = multi_axis::MultiAxisPlant::create(ma, plant.start_pose, 1e-3, 1);
  if (!probe) {
    std::string why = probe.error().message;
    const std::string key = "plant.start_pose: ";
    if (why.rfind(key, 0) == 0) why = why.substr(key.size());
    p.error("start_pose", why);
  }
}

}  // namespace hil::rig
