#include "controller/control_law.hpp"

#include <algorithm>
#include <cmath>

#include "controller/state_predictor.hpp"
#include "core/checks.hpp"

namespace hil::control {

const char* control_mode_name(ControlMode m) noexcept {
  switch (m) {
    case ControlMode::kIdentify:
      return "identify";
    case ControlMode::kPid:
      return "pid";
    case ControlMode::kBackstepping:
      return "backstepping";
    case ControlMode::kAdaptive:
      return "adaptive";
  }
  return "?";
}

bool identifies(const ControlSettings& s) noexcept {
  return s.mode == ControlMode::kIdentify || s.mode == ControlMode::kAdaptive ||
         (s.mode == ControlMode::kBackstepping && s.identify_in_backstepping);
}

Expected<void> ControlSettings::validate() const {
  Checks c("controller");
  c.above("period", dt_s, 0.0)
      .range_open_low("u_limit_ma", u_limit_ma, 0.0, 1e3)
      .range_open_low("load_rate_lambda_rad_per_s", load_rate_lambda_rad_per_s, 0.0, 1e5);
  for (std::size_t i = 0; i < gains.size(); ++i) {
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string.
    std::string what = "k";
    what += std::to_string(i + 1);
    what += " must be > 0";
    c.that(std::isfinite(gains[i]) && gains[i] > 0.0, "backstepping.k", what);
  }
  return c.nested(pid.validate())
      .nested(identification.validate())
      .nested(reference.validate("controller.reference"))
      .nested(excitation.validate("controller.excitation"))
      .nested(probe.validate("controller.adaptive.probe"))
      .nested(guard.validate())
      .nested(timing.validate())
      .result();
}

ControlLaw::ControlLaw(const ControlSettings& s)
    : s_(s),
      identifier_(s.identification),
      // Far enough back for the guard's slowest detector, and a few samples more.
      checkpoints_(identifier_, std::max(s.guard.frozen_samples + 1, s.guard.max_dropped_run) + 4),
      pid_([&] {
        PidSettings g = s.pid;
        g.u_limit_ma = s.u_limit_ma;
        return g;
      }()),
      backstepping_(s.gains, s.identification.valve, s.u_limit_ma),
      load_svf_(SvfCoefficients::make(s.load_rate_lambda_rad_per_s, s.dt_s)) {}

Expected<ControlLaw> ControlLaw::create(const ControlSettings& s) {
  if (auto ok = s.validate(); !ok) return ok.error();
  return ControlLaw(s);
}

ControlOutput ControlLaw::update(double t_s, const Measurement& m, const SensorVerdict& verdict,
                                 const ReadTiming& read) noexcept {
  ControlOutput out;
  out.reference = s_.reference.evaluate(t_s);
  // The PID's error is of our instant (its gains were tuned so); the record's is of one instant.
  const double pid_error_m = out.reference[0] - m.position_m;
  out.measured_error_m = measured_error(t_s, m, read);
  // Step 1: identify (frozen while the guard finds the data unfit, or they are not finite).
  const bool identify = identifies(s_);
  // The current that acted over the period before this measurement: with the plant applying
  // each command from its next sample, the one before the last.
  // Identification and PID do not use the estimate: their learning waits for finish(), after
  // the command is out (off the hand-off's critical path in lock-step).
  learn_deferred();  // a caller that did not call finish() still learns, one call later
  if (verdict.suspect_samples > 0) forget_run(t_s, verdict.suspect_samples);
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

  if (!verdict.control_ok || !m.finite()) {
    load_started_ = false;
    pid_.reset();
    out.phase = Phase::kSafe;
    out.u_ma = 0.0;
    out.theta = identifier_.theta();
    note_command(t_s, 0.0);
    return out;
  }
  if (!load_started_) {
    load_filter_.reset(m.load_force_n);
    load_started_ = true;
  }
  load_filter_.update(load_svf_, m.load_force_n);

  double u = 0.0;
  switch (s_.mode) {
    case ControlMode::kIdentify:
      out.phase = Phase::kIdentify;
      out.theta = identifier_.theta();
      u = s_.excitation.evaluate(t_s)[0];
      break;
    case ControlMode::kPid:
      out.phase = Phase::kPid;
      out.theta = identifier_.theta();
      u = pid_.update(pid_error_m, s_.dt_s);
      break;
    case ControlMode::kBackstepping:
      out.phase = Phase::kBackstepping;
      out.theta = s_.identification.theta_initial;
      u = compensated_backstepping(t_s, read, m, out.theta);
      break;
    case ControlMode::kAdaptive:
      // Steps 2-3: once the estimate is trustworthy, backstepping uses it every period.
      handed_over_ = handed_over_ || out.trusted;
      out.theta = identifier_.theta();
      if (handed_over_) {
        out.phase = Phase::kBackstepping;
        u = compensated_backstepping(t_s, read, m, out.theta);
      } else {
        out.phase = Phase::kPid;
        u = pid_.update(pid_error_m, s_.dt_s) + s_.probe.evaluate(t_s)[0];
      }
      break;
  }
  out.terms = backstepping_.terms();
  if (!std::isfinite(u)) {
    u = 0.0;
    out.phase = Phase::kSafe;
  }
  u = std::clamp(u, -s_.u_limit_ma, s_.u_limit_ma);
  out.u_ma = u;
  note_command(t_s, u);
  return out;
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
  const double acts_until_s = t_s + (commands_act_next_sample() ? 2.0 : 1.0) * s_.dt_s;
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

double ControlLaw::compensated_backstepping(double t_s, const ReadTiming& read,
                                            const Measurement& m, const Theta& theta) noexcept {
  const LoopTiming& tm = s_.timing;
  const double rate = load_filter_.derivative();
  if (!tm.compensate || !(tm.apply_after_s > 0.0)) {
    return backstepping_.update(s_.reference.evaluate(t_s), m, theta, rate, u_prev_);
  }
  // Our command acts from the plant's next sample, one plant period after the measured
  // instant, while the previous command (u_prev_) holds until then. Aim the reference at that
  // instant and start the law from the state predicted there.
  const double h = tm.apply_after_s;
  const double age_s = sample_age(t_s, read);
  // The plant reads our command at its first sample after it arrives: whole plant periods
  // after the measured instant.
  const double ahead_s = h * std::max(1.0, std::ceil((age_s + tm.command_delay_s) / h - 1e-9));
  const Measurement x = predict_state(m, theta, s_.identification.valve, u_prev_, rate, ahead_s);
  const Derivatives r = s_.reference.evaluate(t_s + read.late_s - age_s + ahead_s);
  return backstepping_.update(r, x, theta, rate, u_prev_);
}

}  // namespace hil::control
