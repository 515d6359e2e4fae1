#include "controller/builtin_laws.hpp"

#include <cmath>
#include <cstring>
#include <iterator>

namespace hil::control {
namespace {

// Each law's keys: the one place their names, defaults (Table 3, Table 5) and ranges are written.
constexpr PidSettings kTable3{};
enum PidKey { kKp, kKi, kKd, kDerivativeFilter };
constexpr LawKey kPidKeys[] = {
    {"kp", kTable3.kp, 0.0, 1e9, true, false, "proportional gain, mA/m (Table 3: 1000)"},
    {"ki", kTable3.ki, 0.0, 1e9, true, false, "integral gain, mA/(m s) (Table 3: 0.01)"},
    {"kd", kTable3.kd, 0.0, 1e9, true, false, "derivative gain, mA s/m (Table 3: 10)"},
    {"derivative_filter_s", kTable3.derivative_filter_s, 1e-6, 10.0, false, false,
     "time constant of the derivative's filter, s"},
};
// Written together as k = [k1, k2, k3, k4] in the experiment files (array_keys).
constexpr LawKey kBacksteppingKeys[] = {
    {"k1", 160.0, 1e-6, 1e9, true, false, "gain of step 1, 1/s (Table 4: 80; Table 5: 160)"},
    {"k2", 160.0, 1e-6, 1e9, true, false, "gain of step 2, 1/s (Table 4: 80; Table 5: 160)"},
    {"k3", 320.0, 1e-6, 1e9, true, false, "gain of step 3, 1/s (Table 4: 160; Table 5: 320)"},
    {"k4", 320.0, 1e-6, 1e9, true, false, "gain of step 4, 1/s (Table 4: 160; Table 5: 320)"},
};

LawDescription described(const char* name, const char* summary, std::span<const LawKey> keys,
                         LawNeeds needs) {
  LawDescription d;
  d.name = name;
  d.summary = summary;
  d.keys = keys;
  d.needs = needs;
  return d;
}

const std::array<LawDescription, slot_of(ControlMode::kExternal)>& registry() {
  static const std::array<LawDescription, slot_of(ControlMode::kExternal)> laws = {
      described("identify", "open loop: the excitation's current, the identifier learning", {},
                {.live_theta = true}),
      described("pid", "PID on the position error (Table 3)", kPidKeys, {.model = false}),
      described("backstepping", "4-step backstepping on the fixed model (Tables 4-5)",
                kBacksteppingKeys, {.live_theta = false, .prediction = true}),
      described("adaptive",
                "the paper's adaptive loop: PID and a probe until theta is trusted, then "
                "backstepping on the live estimate (its gains: pid's and backstepping's)",
                {}, {.live_theta = true, .prediction = true}),
  };
  return laws;
}

}  // namespace

std::span<const LawDescription> builtin_laws() noexcept { return registry(); }

const LawDescription* law_in_slot(ControlMode m, const LawDescription* own) noexcept {
  return m == ControlMode::kExternal ? own : &registry()[slot_of(m)];
}

std::array<const LawDescription*, kLawSlots> held_laws(const LawDescription* own) noexcept {
  std::array<const LawDescription*, kLawSlots> held{};
  for (std::size_t m = 0; m < kLawSlots; ++m)
    held[m] = law_in_slot(static_cast<ControlMode>(m), own);
  return held;
}

bool builtin_mode(std::string_view name, ControlMode& mode) noexcept {
  for (std::size_t i = 0; i < registry().size(); ++i) {
    if (name == registry()[i].name) {
      mode = static_cast<ControlMode>(i);
      return true;
    }
  }
  return false;
}

std::string builtin_law_list() {
  std::string list;
  for (const auto& d : registry()) list += (list.empty() ? "" : ", ") + std::string(d.name);
  return list;
}

bool uses_values_of(ControlMode m, ControlMode of) noexcept {
  return m == of || (m == ControlMode::kAdaptive &&
                     (of == ControlMode::kPid || of == ControlMode::kBackstepping));
}

LawValues initial_values(const LawDescription& d) noexcept {
  LawValues v{};
  for (std::size_t i = 0; i < d.keys.size() && i < v.size(); ++i) v[i] = d.keys[i].initial;
  return v;
}

LawValueTable initial_law_values() noexcept {
  LawValueTable t{};
  for (std::size_t i = 0; i < registry().size(); ++i) t[i] = initial_values(registry()[i]);
  return t;
}

int key_index(const LawDescription& d, std::string_view name) noexcept {
  for (std::size_t i = 0; i < d.keys.size(); ++i) {
    if (name == d.keys[i].name) return static_cast<int>(i);
  }
  return -1;
}

Expected<void> check_key_value(const LawKey& k, double v) {
  if (k.kind != KeyKind::kNumber) return {};  // a string's value is its text
  char range[96];
  std::snprintf(range, sizeof range, "[%.9g, %.9g]", k.min, k.max);
  if (!(v >= k.min && v <= k.max)) {
    return fail("must be in " + std::string(range) + " (" + k.help + ")");
  }
  if (k.integer && v != std::floor(v)) return fail("must be a whole number");
  return {};
}

double law_value(const LawValueTable& t, std::string_view law, std::string_view key,
                 const LawDescription* own) noexcept {
  const auto held = held_laws(own);
  for (std::size_t m = 0; m < held.size(); ++m) {
    if (held[m] == nullptr || law != held[m]->name) continue;
    const int i = key_index(*held[m], key);
    if (i >= 0) return t[m][static_cast<std::size_t>(i)];
  }
  return std::nan("");
}

std::string key_array_base(std::string_view name) {
  const std::size_t end = name.find_last_not_of("0123456789") + 1;
  return end == name.size() ? std::string() : std::string(name.substr(0, end));
}

int array_keys(const LawDescription& d, std::string_view base, int& n) noexcept {
  n = 0;
  int first = -1;
  for (int i = 1; i <= kMaxLawKeys; ++i) {
    const std::string name = std::string(base) + std::to_string(i);
    const int at = key_index(d, name);
    if (at < 0) break;
    if (first < 0) first = at;
    if (at != first + i - 1) break;  // declared in order, side by side
    n = i;
  }
  if (n < 2) {
    n = 0;
    return -1;
  }
  return first;
}

PidLaw::PidLaw(std::span<const double> v, double u_limit_ma, double dt_s) noexcept
    : pid_(PidSettings{.kp = v[kKp],
                       .ki = v[kKi],
                       .kd = v[kKd],
                       .derivative_filter_s = v[kDerivativeFilter],
                       .u_limit_ma = u_limit_ma}),
      dt_s_(dt_s) {}

void PidLaw::retune(std::span<const double> v) noexcept { pid_.set_gains(v[kKp], v[kKi], v[kKd]); }

BacksteppingLaw::BacksteppingLaw(std::span<const double> v, const ValveConstants& valve,
                                 double u_limit_ma) noexcept
    : bs_({v[0], v[1], v[2], v[3]}, valve, u_limit_ma) {}

void BacksteppingLaw::retune(std::span<const double> v) noexcept {
  bs_.set_gains({v[0], v[1], v[2], v[3]});
}

AdaptiveLaw::AdaptiveLaw(PidLaw& pid, BacksteppingLaw& backstepping,
                         const ControlSettings& s) noexcept
    : pid_(pid),
      backstepping_(backstepping),
      probe_(s.probe),
      handover_(s.switch_blend_s, s.dt_s) {}

double AdaptiveLaw::step(const LawInput& in) noexcept {
  // Steps 2-3: once the estimate is trustworthy, backstepping uses it every period.
  if (!handed_over_ && in.theta_trusted) {
    handed_over_ = true;
    const double u = backstepping_.step(in);
    handover_.start(in.u_prev_ma, u);
    return handover_.apply(u);
  }
  if (handed_over_) return handover_.apply(backstepping_.step(in));
  return pid_.step(in) + probe_.evaluate(in.t_s)[0];
}

std::array<std::unique_ptr<Law>, slot_of(ControlMode::kExternal)> make_builtin_laws(
    const ControlSettings& s) {
  const auto values = [&](ControlMode m) {
    const auto& d = registry()[slot_of(m)];
    return std::span<const double>(s.law_values[slot_of(m)].data(), d.keys.size());
  };
  auto pid = std::make_unique<PidLaw>(values(ControlMode::kPid), s.u_limit_ma, s.dt_s);
  auto bs = std::make_unique<BacksteppingLaw>(values(ControlMode::kBackstepping),
                                              s.identification.valve, s.u_limit_ma);
  auto adaptive = std::make_unique<AdaptiveLaw>(*pid, *bs, s);
  return {std::make_unique<IdentifyLaw>(s.excitation), std::move(pid), std::move(bs),
          std::move(adaptive)};
}

}  // namespace hil::control
