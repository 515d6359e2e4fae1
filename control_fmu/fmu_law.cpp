#include "control_fmu/fmu_law.hpp"

#include <algorithm>
#include <cmath>

namespace hil::control {

Expected<std::shared_ptr<const FmuLawMapping>> map_fmu_law(const fmi::ModelDescription& md,
                                                           const FmuLawSettings& s) {
  auto m = std::make_shared<FmuLawMapping>();
  auto outputs = s.outputs;
  if (!s.valve_current.empty()) outputs.insert(outputs.begin(), {"valve_current", s.valve_current});
  if (outputs.empty()) {
    return fail_key("controller.fmu.outputs", "map at least one command (valve_current ...)");
  }
  for (const auto& output : outputs) {
    const std::string& signal = output.first;  // (a lambda below takes it: not a binding)
    const std::string& name = output.second;
    const std::string key = signal == "valve_current" && name == s.valve_current
                                ? "controller.fmu.valve_current"
                                : "controller.fmu.outputs." + signal;
    if (std::count_if(outputs.begin(), outputs.end(),
                      [&](const auto& o) { return o.first == signal; }) > 1) {
      return fail_key(key, "command '" + signal + "' mapped twice");
    }
    auto v = fmi::check_real_signal(md, name, fmi::Causality::kOutput, key);
    if (!v) return v.error();
    m->output_vrs.push_back((*v)->value_reference);
    m->write_names.push_back(signal);
  }
  for (const auto& [source, name] : s.inputs) {
    auto v =
        fmi::check_real_signal(md, name, fmi::Causality::kInput, "controller.fmu.inputs." + source);
    if (!v) return v.error();
    m->input_vrs.push_back((*v)->value_reference);
    const auto rig = std::find(kFmuLawRigInputs.begin(), kFmuLawRigInputs.end(), source);
    if (rig != kFmuLawRigInputs.end()) {
      m->input_sources.push_back(-1 - static_cast<int>(rig - kFmuLawRigInputs.begin()));
      continue;
    }
    // A sensor signal: read once however many inputs it sets.
    auto at = std::find(m->read_names.begin(), m->read_names.end(), source);
    if (at == m->read_names.end()) at = m->read_names.insert(m->read_names.end(), source);
    m->input_sources.push_back(static_cast<int>(at - m->read_names.begin()));
  }
  if (m->input_vrs.empty()) {
    return fail_key("controller.fmu.inputs", "map at least one input (position, reference ...)");
  }
  for (const auto& [name, value] : s.parameters) {
    auto v = fmi::check_start_value(md, name, value, "controller.fmu.parameters." + name);
    if (!v) return v.error();
    m->starts.emplace_back(*v, value);
  }
  // The claims, in the table's units: the FMU takes the values it is mapped to.
  for (const auto& n : m->read_names) m->reads.push_back({n.c_str(), ""});
  for (const auto& n : m->write_names) m->writes.push_back({n.c_str(), ""});
  m->description = fmu_law_description();
  m->description.needs.reads = m->reads;
  m->description.needs.writes = m->writes;
  // An FMU mapped to no sensor (the reference and time alone) is taken as reading the paper's
  // five, as a law that names none.
  return std::shared_ptr<const FmuLawMapping>(std::move(m));
}

const LawDescription& fmu_law_description() {
  static const LawDescription d = [] {
    LawDescription x;
    x.name = "fmu";
    x.summary = "a co-simulation FMU as the law ([controller.fmu])";
    x.needs.model = false;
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
    law->map_ = s.mapping;
  } else {
    auto map = map_fmu_law(fmu->description(), s);
    if (!map) return map.error();
    law->map_ = std::move(*map);
  }
  law->dt_s_ = ctx.dt_s;
  law->values_.assign(law->map_->input_vrs.size(), 0.0);
  law->outputs_.assign(law->map_->output_vrs.size(), 0.0);
  auto in = fmi::start_instance(fmu, "law", law->map_->starts);
  if (!in) return in.error();
  law->fmu_ = std::move(*in);
  if (auto ok = law->fmu_->exit_initialization(); !ok) return ok.error();
  return law;
}

double FmuLaw::step(const LawInput& in) noexcept {
  if (failed_) return NAN;
  const double rig[kFmuLawRigInputs.size()] = {in.reference[0], in.reference[1], in.reference[2],
                                               in.t_s};
  const FmuLawMapping& m = *map_;
  for (std::size_t i = 0; i < values_.size(); ++i) {
    const int src = m.input_sources[i];
    values_[i] = src >= 0 ? (static_cast<std::size_t>(src) < in.read.size() ? in.read[src] : NAN)
                          : rig[-1 - src];
  }
  if (fmu_->set_real(m.input_vrs.data(), values_.size(), values_.data()) > fmi2Warning ||
      // The FMU's own communication points, one period apart: a period the controller held
      // (or spent in the safe state) is not a gap in the FMU's time, which a strict FMU refuses.
      fmu_->do_step(static_cast<double>(steps_++) * dt_s_, dt_s_) > fmi2Warning ||
      fmu_->get_real(m.output_vrs.data(), outputs_.size(), outputs_.data()) > fmi2Warning) {
    failed_ = true;  // the rig's safe state: a non-finite current gives 0 mA
    return NAN;
  }
  return outputs_[0];
}

}  // namespace hil::control
