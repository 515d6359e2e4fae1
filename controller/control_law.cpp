#include "controller/control_law.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "controller/builtin_laws.hpp"
#include "controller/law_library.hpp"
#include "controller/state_predictor.hpp"
#include "core/checks.hpp"

namespace hil::control {

void ControlLaw::LawDeleter::operator()(Law* l) const noexcept {
  if (destroy != nullptr) {
    destroy(l);
  } else {
    delete l;
  }
}

ControlLaw::ControlLaw(const ControlSettings& s, LawPtr external)
    : s_(s),
      identifier_(s.identification),
      axes_(s.identification, s.axes),
      // Far enough back for the guard's slowest detector, and a few samples more.
      checkpoints_(identifier_, std::max(s.guard.frozen_samples + 1, s.guard.max_dropped_run) + 4),
      load_svf_(SvfCoefficients::make(s.load_rate_lambda_rad_per_s, s.dt_s)),
      retune_blend_(s.switch_blend_s, s.dt_s) {
  if (s.law != nullptr && s.mode == ControlMode::kExternal) {
    const LawNeeds& n = s.law->needs;
    for (std::size_t i = 0; n.reference != nullptr && i < s.law->signal_names.size(); ++i) {
      if (std::strcmp(s.law->signal_names[i], n.reference) == 0)
        reference_signal_ = static_cast<int>(i);
    }
    const auto reads = reads_of(n);
    for (std::size_t i = 0; n.output != nullptr && i < reads.size(); ++i) {
      if (std::strcmp(reads[i].name, n.output) == 0) output_read_ = static_cast<int>(i);
    }
  }
  auto own = make_builtin_laws(s);
  for (std::size_t m = 0; m < own.size(); ++m) laws_[m] = LawPtr(own[m].release(), LawDeleter{});
  laws_[static_cast<int>(ControlMode::kExternal)] = std::move(external);
  use(s.mode);
}

void ControlLaw::use(ControlMode mode) noexcept {
  s_.mode = mode;
  law_ = laws_[static_cast<int>(mode)].get();
  needs_ = law_in_slot(mode, s_.law)->needs;
}

Expected<ControlLaw> ControlLaw::create(const ControlSettings& s) {
  if (auto ok = s.validate(); !ok) return ok.error();
  if (s.mode != ControlMode::kExternal) return ControlLaw(s, LawPtr(nullptr, LawDeleter{}));
  const LawDescription& d = *s.law;
  LawContext ctx;
  ctx.dt_s = s.dt_s;
  ctx.u_limit_ma = s.u_limit_ma;
  ctx.valve = s.identification.valve;
  ctx.theta_initial = s.identification.theta_initial;
  ctx.values =
      std::span<const double>(s.law_values[slot_of(ControlMode::kExternal)].data(), d.keys.size());
  const LawWiring& w = s.wiring[slot_of(ControlMode::kExternal)];
  const SignalRange valve{-s.u_limit_ma, s.u_limit_ma};
  ctx.write_range = w.resolved ? std::span<const SignalRange>(w.range.data(), w.write_count)
                               : std::span<const SignalRange>(&valve, 1);
  std::vector<const char*> texts(d.keys.size(), "");
  for (std::size_t i = 0; i < texts.size() && i < s.law_texts.size(); ++i) {
    texts[i] = s.law_texts[i].c_str();
  }
  ctx.texts = texts;
  Law* made = nullptr;
  try {
    made = s.law_factory ? s.law_factory(ctx) : d.create(ctx);
  } catch (const std::exception& e) {
    return fail("controller.law '" + s.law_name + "': its create() threw: " + e.what());
  } catch (...) {
    return fail("controller.law '" + s.law_name + "': its create() threw");
  }
  if (made == nullptr) {
    const std::string why = s.law_factory ? std::string() : law_refusal(d);
    return fail("controller.law '" + s.law_name + "' refused to start" +
                (why.empty() ? std::string(" (its create() gave no law)") : ": " + why));
  }
  return ControlLaw(s, LawPtr(made, LawDeleter{s.law_factory ? nullptr : d.destroy}));
}

const char* ControlLaw::law_name() const noexcept {
  return s_.mode == ControlMode::kExternal ? s_.law->name : control_mode_name(s_.mode);
}

std::span<const char* const> ControlLaw::signal_names() const noexcept {
  if (s_.law == nullptr || !laws_[static_cast<int>(ControlMode::kExternal)]) return {};
  return s_.law->signal_names;
}

void ControlLaw::retune(const Signal& reference, const LawValueTable& values,
                        ControlMode mode) noexcept {
  s_.reference = reference;
  // The command blends when the values of the law in use change (the adaptive loop's: the PID's
  // and backstepping's too).
  bool changed = false;
  for (std::size_t m = 0; m < kLawSlots; ++m) {
    const LawDescription* d = law_in_slot(static_cast<ControlMode>(m), s_.law);
    if (!laws_[m] || d == nullptr) continue;
    const std::size_t n = d->keys.size();
    if (std::equal(values[m].begin(), values[m].begin() + n, s_.law_values[m].begin())) continue;
    s_.law_values[m] = values[m];
    laws_[m]->retune(std::span<const double>(s_.law_values[m].data(), n));
    changed = changed || uses_values_of(s_.mode, static_cast<ControlMode>(m));
  }
  const auto i = static_cast<std::size_t>(mode);
  if (mode != s_.mode && i < laws_.size() && laws_[i]) {
    // A live change of law: the new one starts from the command in force, and the blend
    // takes its first output there.
    use(mode);
    law_->reset({0.0, u_prev_, true});
    changed = true;
  }
  blend_pending_ = blend_pending_ || changed;
}

ControlOutput ControlLaw::update(double t_s, const Measurement& m, const SensorVerdict& verdict,
                                 const ReadTiming& read, std::span<const double> sensors) noexcept {
  ControlOutput out;
  out.reference = s_.reference.evaluate(t_s);
  out.measured_error_m = measured_error(t_s, m, read);
  // Step 1: identify (frozen while the guard finds the data unfit, or they are not finite).
  const bool identify = identifies(s_);
  // The current that acted over the period before this measurement: with the plant applying
  // each command from its next sample, the one before the last.
  // Identification and PID do not use the estimate: their learning waits for finish(), after
  // the command is out (off the hand-off's critical path in lock-step).
  learn_deferred();  // a caller that did not call finish() still learns, one call later
  axes_.flush();
  if (verdict.suspect_samples > 0) forget_run(t_s, verdict.suspect_samples);
  // Each axis's identifier learns as the rig's does, whatever the law (after the command).
  if (read.timely || !verdict.identify_ok) {
    axes_.learn_later(sensors, verdict.identify_ok, t_s, commands_act_next_sample());
  }
  if (identify && (read.timely || !verdict.identify_ok)) {
    const double acted = commands_act_next_sample() ? u_prev2_ : u_prev_;
    if (defers_learning()) {
      deferred_.learn = true;
      deferred_.m = m;
      deferred_.u_ma = acted;
      deferred_.valid = verdict.identify_ok;
      deferred_.t_s = t_s;
    } else {
      learn(m, acted, verdict.identify_ok, t_s);
    }
  }
  out.trusted = identifier_.trusted();
  out.condition = identifier_.condition();
  // The estimate in use: a fixed model's, or the identifier's (theta_initial until it learns).
  out.theta =
      s_.mode == ControlMode::kBackstepping ? s_.identification.theta_initial : identifier_.theta();

  const bool read_ok = gather_reads(m, sensors);
  if (!verdict.control_ok || !m.finite() || !read_ok || law_failed_) {
    load_started_ = false;
    restart_ = true;
    out.phase = Phase::kSafe;
    out.u_ma = 0.0;
    out.theta = identifier_.theta();
    out.law_fault = law_failed_ ? ControlOutput::LawFault::kThrew : ControlOutput::LawFault::kNone;
    note_command(t_s, 0.0);
    axes_.note_later(out.commands, acts_until(t_s));
    return out;
  }
  if (!load_started_) {
    load_filter_.reset(m.load_force_n);
    load_started_ = true;
  }
  load_filter_.update(load_svf_, m.load_force_n);
  if (restart_) {
    // The start of the run, or back from the safe state: from rest, as the valve is.
    law_->reset({t_s, u_prev_, false});
    restart_ = false;
  }
  double u = step_law(law_input(t_s, read, m, out.reference), out);
  const SignalRange r =
      wiring().resolved ? wiring().range[0] : SignalRange{-s_.u_limit_ma, s_.u_limit_ma};
  u = std::clamp(u, r.min, r.max);
  out.u_ma = u;
  out.commands[wiring().resolved ? wiring().writes[0] : 0] = u;
  if (!gather_writes(out)) {
    out.phase = Phase::kSafe;
    out.law_fault = ControlOutput::LawFault::kNonFinite;
    out.commands = {};
    out.u_ma = u = 0.0;
  }
  if (tracks_its_own()) {
    // The law's own reference against the output it declares, at this sample.
    if (reference_signal_ >= 0)
      out.reference = {out.signals[reference_signal_], 0.0, 0.0, 0.0, 0.0};
    const double y = output_read_ >= 0 ? read_[output_read_] : m.position_m;
    out.measured_error_m = out.reference[0] - y;
  }
  note_command(t_s, u);
  axes_.note_later(out.commands, acts_until(t_s));
  return out;
}

double ControlLaw::step_law(const LawInput& in, ControlOutput& out) noexcept {
  const std::int64_t t0 = clock_ns_ != nullptr ? clock_ns_() : 0;
  double u = 0.0;
  try {
    u = law_->step(in);
  } catch (...) {
    // A law must not throw (law.hpp); one that does is not trusted again this run.
    law_failed_ = true;
    out.phase = Phase::kSafe;
    out.law_fault = ControlOutput::LawFault::kThrew;
    return 0.0;
  }
  if (clock_ns_ != nullptr) {
    const std::int64_t ns = clock_ns_() - t0;
    ++law_timing_.steps;
    law_timing_.total_ns += ns;
    law_timing_.max_ns = std::max(law_timing_.max_ns, ns);
    if (static_cast<double>(ns) > s_.law_budget_us * 1e3) ++law_timing_.over_budget;
  }
  out.phase = law_->phase();
  const auto sig = law_->signals();
  for (std::size_t i = 0; i < sig.size() && i < out.signals.size(); ++i) out.signals[i] = sig[i];
  if (!std::isfinite(u)) {
    out.phase = Phase::kSafe;
    out.law_fault = ControlOutput::LawFault::kNonFinite;
    return 0.0;
  }
  if (blend_pending_) {
    retune_blend_.start(u_prev_, u);
    blend_pending_ = false;
  }
  return retune_blend_.apply(u);
}

LawInput ControlLaw::law_input(double t_s, const ReadTiming& read, const Measurement& m,
                               const Derivatives& reference) const noexcept {
  LawInput in;
  in.t_s = t_s;
  in.m = m;
  in.reference = reference;
  in.theta = needs_.live_theta ? &identifier_.theta() : &s_.identification.theta_initial;
  in.theta_trusted = identifier_.trusted();
  in.load_force_rate_n_per_s = load_filter_.derivative();
  in.u_prev_ma = u_prev_;
  in.read = std::span<const double>(read_.data(), read_count_);
  const LoopTiming& tm = s_.timing;
  if (!tm.compensate || !(tm.apply_after_s > 0.0)) {
    in.reference_ahead = reference;
    in.predicted = m;
    return in;
  }
  // Our command acts from the plant's next sample, one plant period after the measured
  // instant, while the previous command (u_prev_) holds until then. Aim the reference at that
  // instant and start the law from the state predicted there.
  const double h = tm.apply_after_s;
  const double age_s = sample_age(t_s, read);
  // The plant reads our command at its first sample after it arrives: whole plant periods
  // after the measured instant.
  in.ahead_s = h * std::max(1.0, std::ceil((age_s + tm.command_delay_s) / h - 1e-9));
  in.predicted = needs_.prediction ? predict_state(m, *in.theta, s_.identification.valve, u_prev_,
                                                   in.load_force_rate_n_per_s, in.ahead_s)
                                   : m;
  in.reference_ahead = s_.reference.evaluate(t_s + read.late_s - age_s + in.ahead_s);
  return in;
}

void ControlLaw::forget_run(double t_s, int samples) noexcept {
  // Its first sample was `samples` periods before t_s; half a period of margin for rounding.
  learn_deferred();
  checkpoints_.rewind(identifier_, t_s - (static_cast<double>(samples) + 0.5) * s_.dt_s);
}

void ControlLaw::note_command(double t_s, double u_ma) noexcept {
  u_prev2_ = u_prev_;
  u_prev_ = u_ma;
  // For the identifier's bridge across samples it does not learn from: this command acts
  // over the period ending one period (the plant applying it from its next sample: two) from
  // now, and over every later one until the next command.
  const double acts_until_s = acts_until(t_s);
  if (defers_learning()) {
    deferred_.note = true;
    deferred_.note_t_s = acts_until_s;
    deferred_.note_u_ma = u_ma;
  } else {
    identifier_.note_current(acts_until_s, u_ma);
  }
}

void ControlLaw::learn_deferred() noexcept {
  // In the order update() would have kept: learn from the measurement, then note the command.
  if (deferred_.learn) {
    learn(deferred_.m, deferred_.u_ma, deferred_.valid, deferred_.t_s);
  }
  if (deferred_.note) identifier_.note_current(deferred_.note_t_s, deferred_.note_u_ma);
  deferred_ = {};
}

void ControlLaw::finish(ControlOutput& out) noexcept {
  axes_.flush();
  if (!defers_learning()) return;
  learn_deferred();
  out.trusted = identifier_.trusted();
  out.condition = identifier_.condition();
  out.theta = identifier_.theta();
}

}  // namespace hil::control

namespace hil::control {

double ControlLaw::sample_age(double t_s, const ReadTiming& read) const noexcept {
  // The newest plant sample at the read (late_s after t_s) is of the instant t_s + late_s - age,
  // the plant sampling every apply_after_s. With the clocks' rate error the sampling phase, and
  // the age with it, drifts by clock_error per second of our time. A sample is at least the
  // sensor delay old, and behind_s older if the plant wrote it late.
  const LoopTiming& tm = s_.timing;
  const double h = tm.apply_after_s;
  const double late_s = std::max(0.0, read.late_s);
  if (!(h > 0.0)) return late_s + read.behind_s;  // no timing known: of the instant t_s
  double phase_s =
      std::fmod(tm.sample_age_s + tm.clock_error * t_s + late_s - tm.sensor_delay_s, h);
  if (phase_s < 0.0) phase_s += h;
  return tm.sensor_delay_s + phase_s + read.behind_s;
}

}  // namespace hil::control
