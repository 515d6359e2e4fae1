#include "control_fmu/fmu_law.hpp"

#include <cmath>

namespace hil::control {

Expected<FmuLawMapping> map_fmu_law(const fmi::ModelDescription& md, const FmuLawSettings& s) {
  FmuLawMapping m;
  auto u = fmi::check_real_signal(md, s.valve_current, fmi::Causality::kOutput,
                                  "controller.fmu.valve_current");
  if (!u) return u.error();
  m.valve_current = (*u)->value_reference;
  for (std::size_t i = 0; i < s.inputs.size(); ++i) {
    if (s.inputs[i].empty()) continue;
    auto v = fmi::check_real_signal(md, s.inputs[i], fmi::Causality::kInput,
                                    std::string("controller.fmu.inputs.") + kFmuLawInputNames[i]);
    if (!v) return v.error();
    m.input_vrs.push_back((*v)->value_reference);
    m.input_sources.push_back(static_cast<int>(i));
  }
  if (m.input_vrs.empty()) {
    return fail_key("controller.fmu.inputs", "map at least one input (position, reference ...)");
  }
  for (const auto& [name, value] : s.parameters) {
    auto v = fmi::check_start_value(md, name, value, "controller.fmu.parameters." + name);
    if (!v) return v.error();
    m.starts.emplace_back(*v, value);
  }
  return m;
}

const LawDescription& fmu_law_description() {
  static const LawDescription d = [] {
    LawDescription x;
    x.name = "fmu";
    x.summary = "a co-simulation FMU as the law ([controller.fmu])";
    return x;
  }();
  return d;
}

Expected<std::unique_ptr<FmuLaw>> FmuLaw::create(const FmuLawSettings& s, const LawContext& ctx) {
  // The loader's open and mapping where it made them (the controller's process), else made here.
  std::shared_ptr<const fmi::Fmu> fmu = s.fmu;
  if (!fmu) {
    auto opened = fmi::open_fmu(s.path, s.guid, "controller.fmu.guid");
    if (!opened) return opened.error();
    fmu = *opened;
  }
  std::unique_ptr<FmuLaw> law(new FmuLaw());
  if (s.mapping) {
    law->map_ = *s.mapping;
  } else {
    auto map = map_fmu_law(fmu->description(), s);
    if (!map) return map.error();
    law->map_ = std::move(*map);
  }
  law->dt_s_ = ctx.dt_s;
  law->values_.assign(law->map_.input_vrs.size(), 0.0);
  auto in = fmi::start_instance(fmu, "law", law->map_.starts);
  if (!in) return in.error();
  law->fmu_ = std::move(*in);
  if (auto ok = law->fmu_->exit_initialization(); !ok) return ok.error();
  return law;
}

double FmuLaw::step(const LawInput& in) noexcept {
  if (failed_) return NAN;
  const double by_source[kFmuLawInputNames.size()] = {
      in.m.position_m,       in.m.velocity_m_per_s, in.m.load_pressure_pa,
      in.m.spool_position_m, in.m.load_force_n,     in.reference[0],
      in.reference[1],       in.reference[2],       in.t_s};
  for (std::size_t i = 0; i < values_.size(); ++i) {
    values_[i] = by_source[map_.input_sources[i]];
  }
  double u = NAN;
  if (fmu_->set_real(map_.input_vrs.data(), values_.size(), values_.data()) > fmi2Warning ||
      // The FMU's own communication points, one period apart: a period the controller held
      // (or spent in the safe state) is not a gap in the FMU's time, which a strict FMU refuses.
      fmu_->do_step(static_cast<double>(steps_++) * dt_s_, dt_s_) > fmi2Warning ||
      fmu_->get_real(&map_.valve_current, 1, &u) > fmi2Warning) {
    failed_ = true;  // the rig's safe state: a non-finite current gives 0 mA
    return NAN;
  }
  return u;
}

}  // namespace hil::control
