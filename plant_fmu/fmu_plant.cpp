#include "plant_fmu/fmu_plant.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/clock.hpp"

namespace hil::plant {
namespace {

// The rig's own settings as start values of the parameters of the same names.
std::vector<std::pair<std::string, fmi::StartValue>> rig_starts(const RigPlantSide& rig) {
  std::vector<std::pair<std::string, fmi::StartValue>> out;
  for (const auto& [name, member] : cylinder_fields()) out.emplace_back(name, rig.params.*member);
  const LimitSettings& l = rig.limits;
  out.emplace_back("end_stops", l.end_stops);
  out.emplace_back("stroke_m", l.stroke_m);
  out.emplace_back("stop_stiffness_n_per_m", l.stop_stiffness_n_per_m);
  out.emplace_back("stop_damping_n_s_per_m", l.stop_damping_n_s_per_m);
  out.emplace_back("pressure_limit", l.pressure_limit);
  out.emplace_back("sign_gain_per_m", l.sign_gain_per_m);
  const double load[5] = {rig.load.base_n, rig.load.amplitude_n, rig.load.frequency_hz,
                          rig.load.step_n, rig.load.step_time_s};
  for (int i = 0; i < 5; ++i) out.emplace_back(kLoadParameterNames[i], load[i]);
  out.emplace_back("substeps", static_cast<long long>(rig.substeps));
  out.emplace_back("start_held", rig.initial_position_m.has_value());
  out.emplace_back("initial_position_m", rig.initial_position_m.value_or(0.0));
  return out;
}

Expected<unsigned> signal(const fmi::ModelDescription& md, const std::string& name,
                          fmi::Causality c, const std::string& key) {
  auto v = fmi::check_real_signal(md, name, c, key);
  if (!v) return v.error();
  return (*v)->value_reference;
}

}  // namespace

Expected<FmuMapping> map_fmu(const fmi::ModelDescription& md, const FmuPlantSettings& s,
                             const RigPlantSide& rig) {
  FmuMapping m;
  auto u = signal(md, s.valve_current, fmi::Causality::kInput, "plant.fmu.valve_current");
  if (!u) return u.error();
  m.valve_current = *u;
  if (!s.load_force.empty()) {
    if (s.rig_parameters) {
      return fail_key("plant.fmu.load_force",
                      "with plant.fmu.rig_parameters the load goes in by the load_* parameters; "
                      "give one or the other");
    }
    auto f = signal(md, s.load_force, fmi::Causality::kInput, "plant.fmu.load_force");
    if (!f) return f.error();
    m.load_force = *f;
  }
  // An output left unmapped is read by no sensor signal (the signal table's routes are checked
  // against these); load_force unmapped is the rig's load profile.
  for (int i = 0; i < 5; ++i) {
    if (s.outputs[i].empty()) continue;
    if (!s.output_read[i]) {
      const fmi::Variable* v = md.find(s.outputs[i]);
      if (v == nullptr || v->causality != fmi::Causality::kOutput) continue;
    }
    auto o = signal(md, s.outputs[i], fmi::Causality::kOutput,
                    std::string("plant.fmu.outputs.") + kPlantOutputNames[i]);
    if (!o) return o.error();
    m.outputs[i] = *o;
  }
  if (s.command_inputs.size() > kMaxFmuCommands) {
    return fail_key("signals",
                    "at most " + std::to_string(kMaxFmuCommands) + " FMU command inputs");
  }
  for (const auto& name : s.command_inputs) {
    auto c = signal(md, name, fmi::Causality::kInput, "signals.sink");
    if (!c) return c.error();
    if (*c == m.valve_current || *c == m.load_force) {
      return fail_key("signals.sink", "'" + name + "' is the FMU's valve current or load input");
    }
    m.command_inputs.push_back(*c);
  }
  std::vector<std::pair<std::string, fmi::StartValue>> starts;
  if (s.rig_parameters) starts = rig_starts(rig);
  const std::size_t rig_count = starts.size();
  for (const auto& p : s.parameters) starts.push_back(p);
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const auto& [name, value] = starts[i];
    const std::string key =
        i < rig_count ? "plant.fmu.rig_parameters" : "plant.fmu.parameters." + name;
    auto v = fmi::check_start_value(md, name, value, key);
    if (!v) return v.error();
    m.starts.emplace_back(*v, value);
  }
  if (s.rig_parameters) {
    for (int i = 0; i < 5; ++i)
      m.load_parameters[i] = md.find(kLoadParameterNames[i])->value_reference;
  }
  if (s.record.size() > kMaxFmuRecorded) {
    return fail_key("plant.fmu.record",
                    "at most " + std::to_string(kMaxFmuRecorded) + " variables");
  }
  for (const auto& name : s.record) {
    // An input of a command signal is recorded as it was set; else the FMU's outputs.
    const bool command =
        std::find(s.command_inputs.begin(), s.command_inputs.end(), name) != s.command_inputs.end();
    auto r = signal(md, name, command ? fmi::Causality::kInput : fmi::Causality::kOutput,
                    "plant.fmu.record");
    if (!r) return r.error();
    m.record_names.push_back(name);
    m.record.push_back(*r);
  }
  std::array<unsigned, kThetaCount> theta{};
  bool all = true;
  for (int i = 0; i < kThetaCount; ++i) {
    const fmi::Variable* v = md.find(kThetaNames[i]);
    all = all && v != nullptr && v->type == fmi::VarType::kReal;
    if (all) theta[i] = v->value_reference;
  }
  if (all) m.theta = theta;
  for (const auto& c : rig.changes) {
    const fmi::Variable* v = md.find(c.parameter);
    if (v == nullptr || v->type != fmi::VarType::kReal ||
        v->causality != fmi::Causality::kParameter ||
        v->variability != fmi::Variability::kTunable) {
      return fail_key("plant.changes.parameter",
                      "'" + c.parameter + "' is not a tunable Real parameter of the FMU '" +
                          md.model_name + "'");
    }
    m.change_targets.push_back(v->value_reference);
  }
  return m;
}

Expected<std::unique_ptr<FmuPlant>> FmuPlant::create(const FmuPlantSettings& s,
                                                     const RigPlantSide& rig) {
  // The loader's open and mapping where it made them (the plant's process), else made here.
  std::shared_ptr<const fmi::Fmu> fmu = s.fmu;
  if (!fmu) {
    auto opened = fmi::open_fmu(s.path, s.guid, "plant.fmu.guid");
    if (!opened) return opened.error();
    fmu = *opened;
  }
  std::unique_ptr<FmuPlant> p(new FmuPlant());
  if (s.mapping) {
    p->map_ = *s.mapping;
  } else {
    auto map = map_fmu(fmu->description(), s, rig);
    if (!map) return map.error();
    p->map_ = std::move(*map);
  }
  p->period_s_ = rig.period_s;
  // Stepped faster than it computes: outputs held for several plant periods, a lag the rig
  // cannot see in the values. Said once, as an event and in the summary.
  if (const auto step = fmu->description().default_step_size_s;
      step && *step > rig.period_s * (1.0 + 1e-9)) {
    std::snprintf(p->step_size_warning_, sizeof(p->step_size_warning_),
                  "the FMU's DefaultExperiment stepSize %g s is larger than the plant period %g s: "
                  "an FMU with a fixed internal step moves its outputs only every %g s",
                  *step, rig.period_s, *step);
    p->step_size_warning_pending_ = true;
  }
  p->load_ = rig.load;
  p->rig_load_ = s.rig_parameters;
  p->changes_ = rig.changes;
  std::vector<std::size_t> order(p->changes_.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](auto a, auto b) { return rig.changes[a].time_s < rig.changes[b].time_s; });
  std::vector<unsigned> targets;
  for (std::size_t i = 0; i < order.size(); ++i) {
    p->changes_[i] = rig.changes[order[i]];
    targets.push_back(p->map_.change_targets[order[i]]);
  }
  p->map_.change_targets = targets;
  p->input_vrs_[0] = p->map_.valve_current;
  p->input_vrs_[1] = p->map_.load_force;
  p->input_count_ = p->map_.load_force != FmuMapping::kNone ? 2 : 1;
  p->command_at_ = p->input_count_;
  for (const unsigned vr : p->map_.command_inputs) p->input_vrs_[p->input_count_++] = vr;
  for (int i = 0; i < 5; ++i) {
    p->output_slot_[i] = -1;
    if (p->map_.outputs[i] != FmuMapping::kNone) {
      p->output_slot_[i] = static_cast<int>(p->output_count_);
      p->output_vrs_[p->output_count_++] = p->map_.outputs[i];
    }
  }
  auto in = fmi::start_instance(fmu, "plant", p->map_.starts);
  if (!in) return in.error();
  p->fmu_ = std::move(*in);
  // The valve centred, F_L(0), every other command 0.
  p->input_values_.fill(0.0);
  p->input_values_[1] = p->load_.force_n(0.0);
  if (const fmi2Status st =
          p->fmu_->set_real(p->input_vrs_.data(), p->input_count_, p->input_values_.data());
      st > fmi2Warning) {
    return p->fmu_->error_of("fmi2SetReal (the inputs at t = 0)", st);
  }
  if (auto ok = p->fmu_->exit_initialization(); !ok) return ok.error();
  p->theta_.fill(NAN);
  if (p->map_.theta) (void)p->fmu_->get_real(p->map_.theta->data(), kThetaCount, p->theta_.data());
  p->read_outputs();
  if (p->failed_) return fail("FMU '" + s.path + "': " + p->failure_ + p->fmu_->log().held());
  return p;
}

void FmuPlant::read_outputs() noexcept {
  const fmi2Status st = fmu_->get_real(output_vrs_.data(), output_count_, outputs_.data());
  if (st > fmi2Warning) return fail_with("fmi2GetReal (outputs)", st);
  for (int i = 0; i < 4; ++i) signals_[i] = outputs_[static_cast<std::size_t>(output_slot_[i])];
  // A model that left physics: the run ends, as a diverged built-in plant's does.
  if (!signals_.allFinite()) {
    failed_ = true;
    std::snprintf(failure_, sizeof(failure_),
                  "FMU outputs not finite at t = %.6f s: plant stopped, run ended", time_s());
    return;
  }
  if (!map_.record.empty()) {
    const fmi2Status r = fmu_->get_real(map_.record.data(), map_.record.size(), recorded_.data());
    if (r > fmi2Warning) return fail_with("fmi2GetReal (record)", r);
  }
}

double FmuPlant::load_force_n() const noexcept {
  return output_slot_[4] >= 0 ? outputs_[static_cast<std::size_t>(output_slot_[4])]
                              : load_.force_n(time_s());
}

void FmuPlant::set_load(const LoadProfile& load) noexcept {
  load_ = load;
  load_pending_ = rig_load_;
}

void FmuPlant::fail_with(const char* call, fmi2Status st) noexcept {
  failed_ = true;
  std::snprintf(failure_, sizeof(failure_),
                "FMU %s returned %s at t = %.6f s: plant stopped, run ended", call,
                fmi::status_name(st), time_s());
}

void FmuPlant::apply_changes(double t) noexcept {
  bool retheta = false;
  while (changes_done_ < changes_.size() && t >= changes_[changes_done_].time_s - 1e-12) {
    const unsigned vr = map_.change_targets[changes_done_];
    double v = 0.0;
    if (fmu_->get_real(&vr, 1, &v) <= fmi2Warning) {
      v *= changes_[changes_done_].factor;
      if (fmu_->set_real(&vr, 1, &v) > fmi2Warning)
        return fail_with("fmi2SetReal (change)", fmi2Error);
    }
    ++changes_done_;
    retheta = true;
  }
  if (load_pending_) {
    load_pending_ = false;
    const double load[5] = {load_.base_n, load_.amplitude_n, load_.frequency_hz, load_.step_n,
                            load_.step_time_s};
    if (fmu_->set_real(map_.load_parameters.data(), 5, load) > fmi2Warning) {
      return fail_with("fmi2SetReal (load)", fmi2Error);
    }
  }
  if (retheta) pending_theta_ = true;
}

void FmuPlant::set_commands(std::span<const double> values) noexcept {
  for (std::size_t i = 0; i < values.size() && command_at_ + i < input_count_; ++i) {
    input_values_[command_at_ + i] = values[i];
  }
}

void FmuPlant::advance(double valve_current_ma) noexcept {
  if (failed_) return;
  const double t0 = time_s();
  apply_changes(t0);
  if (failed_) return;
  // The valve current, the load force if the rig drives it, the other commands, in one call.
  input_values_[0] = valve_current_ma;
  if (command_at_ > 1) input_values_[1] = load_.force_n(t0);
  fmi2Status st = fmu_->set_real(input_vrs_.data(), input_count_, input_values_.data());
  if (st > fmi2Warning) return fail_with("fmi2SetReal (inputs)", st);
  // Two clock reads cost a third of the cylinder's step here: one step in timing_stride_.
  if (static_cast<std::uint64_t>(steps_) % timing_stride_ == 0) {
    const std::int64_t begin = monotonic_ns();
    st = fmu_->do_step(t0, period_s_);
    const double us = static_cast<double>(monotonic_ns() - begin) / 1e3;
    ++timing_.timed;
    timing_.sum_us += us;
    timing_.max_us = std::max(timing_.max_us, us);
    if (us > period_s_ * 1e6) ++timing_.over_period;
  } else {
    st = fmu_->do_step(t0, period_s_);
  }
  ++timing_.steps;
  if (st == fmi2Warning) ++warnings_;
  if (st > fmi2Warning) return fail_with("fmi2DoStep", st);
  ++steps_;
  if (pending_theta_ && map_.theta) {
    (void)fmu_->get_real(map_.theta->data(), kThetaCount, theta_.data());
  }
  pending_theta_ = false;
  read_outputs();
}

bool FmuPlant::take_message(PlantMessage& out) noexcept {
  if (step_size_warning_pending_) {
    step_size_warning_pending_ = false;
    out.error = false;
    // An event's text is short: the summary carries the whole sentence.
    std::snprintf(out.text, sizeof(out.text),
                  "FMU stepSize %g s > plant period %g s: outputs move every %g s",
                  *description().default_step_size_s, period_s_,
                  *description().default_step_size_s);
    return true;
  }
  fmi::FmuMessage m;
  if (!fmu_->log().pop(m)) return false;
  out.error = m.status > fmi2Warning;
  std::snprintf(out.text, sizeof(out.text), "FMU: %s", m.text);
  return true;
}

}  // namespace hil::plant
