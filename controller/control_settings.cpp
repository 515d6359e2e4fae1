#include "controller/control_settings.hpp"

#include "controller/builtin_laws.hpp"
#include "core/checks.hpp"

namespace hil::control {

const char* control_mode_name(ControlMode m) noexcept {
  return m == ControlMode::kExternal ? "law" : law_in_slot(m, nullptr)->name;
}

bool identifies(const ControlSettings& s) noexcept {
  const LawDescription* d = law_in_slot(s.mode, s.law);
  return (d != nullptr && d->needs.live_theta) ||
         (s.mode == ControlMode::kBackstepping && s.identify_in_backstepping);
}

Expected<void> ControlSettings::validate() const {
  Checks c("controller");
  c.above("period", dt_s, 0.0)
      .range_open_low("u_limit_ma", u_limit_ma, 0.0, 1e3)
      .range_open_low("load_rate_lambda_rad_per_s", load_rate_lambda_rad_per_s, 0.0, 1e5)
      .range("switch_blend_s", switch_blend_s, 0.0, 10.0)
      .range_open_low("law_budget_us", law_budget_us, 0.0, 1e6);
  c.that(mode != ControlMode::kExternal || law != nullptr || law_unresolved, "law",
         "names a law of its own but none was loaded");
  // Every law's values against its keys (the loader checks them where the file has them).
  for (std::size_t m = 0; m < kLawSlots; ++m) {
    const LawDescription* d = law_in_slot(static_cast<ControlMode>(m), law);
    if (d == nullptr || (m == slot_of(ControlMode::kExternal) && mode != ControlMode::kExternal))
      continue;
    for (std::size_t i = 0; i < d->keys.size(); ++i) {
      const auto ok = check_key_value(d->keys[i], law_values[m][i]);
      if (!ok) c.that(false, std::string(d->name) + "." + d->keys[i].name, ok.error().message);
    }
  }
  return c.nested(identification.validate())
      .nested(reference.validate("controller.reference"))
      .nested(excitation.validate("controller.excitation"))
      .nested(probe.validate("controller.adaptive.probe"))
      .nested(guard.validate())
      .nested(timing.validate())
      .result();
}

}  // namespace hil::control
