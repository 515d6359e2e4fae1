// [plant] and [load] (experiment/config_sections.hpp).
#include <filesystem>

#include "experiment/config_sections.hpp"
#include "plant_fmu/fmu_plant.hpp"

namespace hil::rig {

void read_params(Section& p, plant::CylinderSettings& c) {
  p.get("spring_stiffness_n_per_m", c.spring_stiffness_n_per_m);
  p.get("damping_n_s_per_m", c.damping_n_s_per_m);
  p.get("piston_diameter_m", c.piston_diameter_m);
  p.get("rod_diameter_m", c.rod_diameter_m);
  p.get("load_mass_kg", c.load_mass_kg);
  p.get("bulk_modulus_pa", c.bulk_modulus_pa);
  p.get("discharge_coefficient", c.discharge_coefficient);
  p.get("spool_diameter_m", c.spool_diameter_m);
  p.get("supply_pressure_pa", c.supply_pressure_pa);
  p.get("tanh_gain_per_m", c.tanh_gain_per_m);
  p.get("oil_density_kg_per_m3", c.oil_density_kg_per_m3);
  p.get("valve_time_constant_s", c.valve_time_constant_s);
  p.get("valve_gain_m_per_ma", c.valve_gain_m_per_ma);
  p.get("leak_gap_width_m", c.leak_gap_width_m);
  p.get("leak_gap_height_m", c.leak_gap_height_m);
  p.get("oil_viscosity_pa_s", c.oil_viscosity_pa_s);
  p.get("leak_length_m", c.leak_length_m);
  p.get("total_volume_m3", c.total_volume_m3);
}

void read_limits(Section l, plant::LimitSettings& lim) {
  l.get("end_stops", lim.end_stops);
  l.get("stroke_m", lim.stroke_m);
  l.get("stop_stiffness_n_per_m", lim.stop_stiffness_n_per_m);
  l.get("stop_damping_n_s_per_m", lim.stop_damping_n_s_per_m);
  l.get("pressure_limit", lim.pressure_limit);
  l.get("sign_gain_per_m", lim.sign_gain_per_m);
  l.finish();
}

namespace {

void read_changes(Section& p, std::vector<plant::ParameterChange>& changes) {
  auto* arr = p.array_of_tables("changes");
  if (arr == nullptr) return;
  for (auto& e : *arr) {
    auto* t = e.as_table();
    if (t == nullptr) p.error("changes", "expected [[plant.changes]] tables");
    Section ch(*t, p.key_path("changes"), p.file());
    plant::ParameterChange change;
    ch.require("time_s", change.time_s);
    ch.require("parameter", change.parameter);
    ch.require("factor", change.factor);
    ch.finish();
    changes.push_back(change);
  }
}

void read_fmu(Section f, plant::FmuPlantSettings& fmu) {
  f.require("path", fmu.path, "missing: plant.model = \"fmu\" needs the FMU's path");
  fmu.path = resolve_against(f, fmu.path);
  f.table().insert_or_assign("path", fmu.path);  // the resolved file shows where it was found
  f.get("guid", fmu.guid);
  f.get("valve_current", fmu.valve_current);
  f.get("load_force", fmu.load_force);
  f.get("rig_parameters", fmu.rig_parameters);
  f.get_strings("record", fmu.record);
  Section out = f.sub("outputs");
  for (int i = 0; i < kSensorCount; ++i) out.get(kSensorNames[i], fmu.outputs[i]);
  out.finish();
  read_fmu_starts(f.sub("parameters"), fmu.parameters);
  f.finish();
}

}  // namespace

void read_fmu_starts(Section s, std::vector<std::pair<std::string, fmi::StartValue>>& out) {
  for (auto&& [key, node] : s.table()) {
    const std::string k(key.str());
    fmi::StartValue v;
    if (auto d = node.value_exact<double>()) {
      v = *d;
    } else if (auto i = node.value_exact<std::int64_t>()) {
      v = static_cast<long long>(*i);
    } else if (auto b = node.value_exact<bool>()) {
      v = *b;
    } else if (auto str = node.value_exact<std::string>()) {
      v = *str;
    } else {
      s.error(k, "expected a number, an integer, a boolean or a string");
    }
    out.emplace_back(k, v);
  }
}

// The FMU opened (its process's one open) and the mapping checked against its model
// description, so that a wrong name or type stops the run before it starts; the message names
// the key and the variable. Both go with the settings to the plant that runs them.
void open_plant_fmu(Section& p, PlantSettings& plant) {
  auto fmu = fmi::open_fmu(plant.fmu.path, plant.fmu.guid, "plant.fmu.guid");
  if (!fmu) throw ConfigError(p.file() + ": key 'plant.fmu.path': " + fmu.error().message);
  const plant::RigPlantSide rig{plant.params,  plant.limits,   plant.load,
                                plant.changes, plant.substeps, plant.initial_position_m,
                                plant.period_s};
  auto m = plant::map_fmu((*fmu)->description(), plant.fmu, rig);
  if (!m) throw ConfigError(p.file() + ": " + m.error().message);
  plant.fmu.fmu = *fmu;
  plant.fmu.mapping = std::make_shared<const plant::FmuMapping>(std::move(*m));
}

std::string resolve_against(const Section& s, const std::string& path) {
  if (path.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(s.file()).parent_path() / path).lexically_normal().string();
}

void read_plant(Section p, PlantSettings& plant) {
  p.get_choice("model", plant.model,
               {{"cylinder", plant::PlantModelKind::kCylinder},
                {"fmu", plant::PlantModelKind::kFmu},
                {"multi_axis", plant::PlantModelKind::kMultiAxis}});
  if (plant.model == plant::PlantModelKind::kFmu) {
    read_fmu(p.sub("fmu"), plant.fmu);
  } else if (p.has("fmu")) {
    p.error("fmu", "[plant.fmu] is read only with plant.model = \"fmu\"");
  }
  read_params(p, plant.params);
  // Table 1 lists gravity; F_L is given directly (Table 1: 1000 N), so it is read and unused.
  double gravity_m_per_s2 = 9.81;
  p.get("gravity_m_per_s2", gravity_m_per_s2);
  p.get("substeps", plant.substeps);
  p.get("period_s", plant.period_s);
  p.get("initial_position_m", plant.initial_position_m);
  read_limits(p.sub("limits"), plant.limits);
  if (plant.model == plant::PlantModelKind::kMultiAxis) {
    read_multi_axis(p, plant);
  } else {
    for (const char* k : {"body", "geometry", "legs", "start_pose"}) {
      if (p.has(k)) p.error(k, "read only with plant.model = \"multi_axis\"");
    }
  }
  read_changes(p, plant.changes);
  p.finish();
}

void read_load(Section l, plant::LoadProfile& load) {
  l.get("base_n", load.base_n);
  l.get("amplitude_n", load.amplitude_n);
  l.get("frequency_hz", load.frequency_hz);
  l.get("step_n", load.step_n);
  l.get("step_time_s", load.step_time_s);
  l.finish();
}

Expected<void> PlantSettings::validate() const {
  Checks c("plant");
  c.nested(params.validate()).nested(limits.validate()).nested(load.validate());
  c.range("substeps", substeps, 1, 1000).range("period_s", period_s, 1e-5, 1.0);
  if (initial_position_m) c.range("initial_position_m", *initial_position_m, -10.0, 10.0);
  c.that(changes.size() <= plant::kMaxParameterChanges, "changes",
         "at most " + std::to_string(plant::kMaxParameterChanges) + " changes");
  for (const auto& ch : changes) {
    c.at_least("changes.time_s", ch.time_s, 0.0)
        .range_open_low("changes.factor", ch.factor, 0.0, 1e6);
    if (model == plant::PlantModelKind::kFmu) continue;  // an FMU parameter: checked at load
    plant::CylinderSettings probe;  // the change applied to Table 1 must give a valid plant
    if (auto ok = probe.scale(ch.parameter, ch.factor); !ok) {
      c.that(false, "changes.parameter", ok.error().message);
    }
  }
  return c.result();
}

}  // namespace hil::rig
