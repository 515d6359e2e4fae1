// [controller] and its signals (experiment/config_sections.hpp).
#include <cmath>
#include <filesystem>

#include "control_fmu/fmu_law.hpp"
#include "controller/law_library.hpp"
#include "experiment/config_sections.hpp"

namespace hil::rig {
namespace {

using control::SignalKind;

void read_tones(Section& s, control::Signal& g) {
  auto* arr = s.array("tones", "an array of tones");
  if (arr == nullptr || arr->empty() || arr->size() > control::Signal::kMaxTones) {
    s.error("tones", "expected 1 to 4 tones [amplitude, frequency_hz, phase_rad]");
  }
  g.tone_count = 0;
  for (auto& e : *arr) {
    auto* tone = e.as_array();
    if (tone == nullptr || tone->size() < 2 || tone->size() > 3) {
      s.error("tones",
              "each tone is [amplitude, frequency_hz] or [amplitude, frequency_hz, phase_rad]");
    }
    std::array<double, 3> v{0, 0, 0};
    for (std::size_t i = 0; i < tone->size(); ++i) {
      auto d = (*tone)[i].value<double>();
      if (!d) s.error("tones", "tone entries must be numbers");
      v[i] = *d;
    }
    g.tones[g.tone_count++] = {v[0], v[1], v[2]};
  }
}

void read_identification(Section i, control::IdentifierSettings& id) {
  i.get_choice("method", id.method,
               {{"interval_means", control::DerivativeMethod::kIntervalMeans},
                {"svf", control::DerivativeMethod::kStateVariableFilter},
                {"backward_difference", control::DerivativeMethod::kBackwardDifference}});
  i.get("forgetting", id.rls.forgetting);
  i.get("initial_covariance", id.rls.initial_covariance);
  i.get("max_trace", id.rls.max_trace);
  i.get("svf_lambda_rad_per_s", id.svf_lambda_rad_per_s);
  i.get("monitor_every", id.monitor_every);
  i.get("trusted_condition", id.trusted_condition);
  i.get("trusted_min_samples", id.trusted_min_samples);
  i.get("resume_after_s", id.resume_after_s);
  i.get("stall_hold_s", id.stall_hold_s);
  i.get("compensate_noise", id.compensate_noise);
  i.get("min_direction_snr", id.min_direction_snr);
  i.get("per_axis", id.per_axis);
  i.finish();
}

void read_theta(Section t, Theta& theta) {
  for (int i = 0; i < kThetaCount; ++i) t.require(kThetaNames[i], theta[i]);
  t.finish();
}

// A law's keys, [controller.<law>], as the law declares them, into v. Keys named k1..kN may
// be written together as one array k (backstepping's k = [k1, k2, k3, k4]); a kN of its own
// wins over its element. The section stays open for the rig's own keys beside the law's.
void read_law_keys(Section& l, const control::LawDescription& d, control::LawValues& v,
                   std::vector<std::string>* texts = nullptr) {
  v = control::initial_values(d);
  // String keys: their text (a path resolved against the file, written back resolved so
  // that the run folder's config.toml holds where it was found).
  std::vector<std::string> text(d.keys.size());
  for (std::size_t i = 0; i < d.keys.size(); ++i) {
    const control::LawKey& k = d.keys[i];
    if (k.kind == control::KeyKind::kNumber || !l.has(k.name)) continue;
    l.get(k.name, text[i]);
    if (k.kind == control::KeyKind::kPath && !text[i].empty()) {
      text[i] = resolve_against(l, text[i]);
      l.table().insert_or_assign(k.name, text[i]);
    }
  }
  if (texts != nullptr) *texts = std::move(text);
  std::vector<std::string> spelled_by(d.keys.size());  // the array a key was read from
  for (const control::LawKey& k : d.keys) {
    const std::string base = control::key_array_base(k.name);
    int n = 0;
    const int first = base.empty() ? -1 : control::array_keys(d, base, n);
    if (first < 0 || !l.has(base) || !spelled_by[first].empty()) continue;
    std::vector<double> a(v.begin() + first, v.begin() + first + n);
    l.get_numbers(base, a, static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      v[first + i] = a[i];
      spelled_by[first + i] = base;
    }
  }
  for (std::size_t i = 0; i < d.keys.size(); ++i) {
    const control::LawKey& k = d.keys[i];
    if (k.kind != control::KeyKind::kNumber) continue;
    if (spelled_by[i].empty() || l.has(k.name)) {
      l.get(k.name, v[i]);
      spelled_by[i].clear();
    }
    if (auto ok = control::check_key_value(k, v[i]); !ok) {
      l.error(spelled_by[i].empty() ? k.name : spelled_by[i],
              (spelled_by[i].empty() ? "" : std::string(k.name) + " ") + ok.error().message);
    }
  }
}

// controller.law = "fmu": [controller.fmu]. With open_fmu (the controller's process) the FMU is
// opened and the mapping checked against its model description here, so that a wrong name or
// type stops the run before it starts; both go to the law the controller makes
// (ControlSettings::law_factory).
void read_fmu_law(Section f, control::ControlSettings& s, bool open_fmu) {
  control::FmuLawSettings fmu;
  f.require("path", fmu.path, "missing: controller.law = \"fmu\" needs the FMU's path");
  fmu.path = resolve_against(f, fmu.path);
  f.table().insert_or_assign("path", fmu.path);  // the resolved file shows where it was found
  f.get("guid", fmu.guid);
  f.get("valve_current", fmu.valve_current);
  // Keys: a sensor signal of the table or a rig input; the table judges the signals' names.
  const auto pairs = [](Section sec, std::vector<std::pair<std::string, std::string>>& out) {
    for (const std::string& key : sec.unread()) {
      std::string name;
      sec.get(key, name);
      out.emplace_back(key, name);
    }
    sec.finish();
  };
  pairs(f.sub("inputs"), fmu.inputs);
  const bool outputs = f.has("outputs");
  pairs(f.sub("outputs"), fmu.outputs);
  // With [controller.fmu.outputs] the valve current is one of them only if named there or by
  // controller.fmu.valve_current.
  if (outputs && !f.has("valve_current")) fmu.valve_current.clear();
  read_fmu_starts(f.sub("parameters"), fmu.parameters);
  f.finish();
  s.mode = control::ControlMode::kExternal;
  s.law_name = "fmu";
  s.law_library = fmu.path;
  s.law = &control::fmu_law_description();
  s.law_unresolved = !open_fmu;
  if (!open_fmu) return;
  auto opened = fmi::open_fmu(fmu.path, fmu.guid, "controller.fmu.guid");
  if (!opened)
    throw ConfigError(f.file() + ": key 'controller.fmu.path': " + opened.error().message);
  auto m = control::map_fmu_law((*opened)->description(), fmu);
  if (!m) throw ConfigError(f.file() + ": " + m.error().message);
  fmu.fmu = *opened;
  fmu.mapping = *m;
  s.law = &fmu.mapping->description;  // the signals it is mapped to (kept by law_factory)
  s.law_factory = [fmu](const control::LawContext& ctx) -> control::Law* {
    auto law = control::FmuLaw::create(fmu, ctx);
    if (!law) throw std::runtime_error(law.error().message);
    return law->release();
  };
}

// controller.law (its older spelling: controller.mode): one of the rig's own, or a law of its
// own from controller.law_library (or the rig's laws folder), loaded with open_law (the
// controller's process; the plant's leaves it and its keys to the controller).
void read_law(Section& c, control::ControlSettings& s, bool open_law) {
  if (c.has("law") && c.has("mode")) {
    c.error("mode", "give controller.law or its older spelling controller.mode, not both");
  }
  const std::string key = c.has("mode") ? "mode" : "law";
  std::string name = control::control_mode_name(s.mode);
  c.get(key, name);
  c.get("law_library", s.law_library);
  c.get("switch_blend_s", s.switch_blend_s);
  c.get("law_budget_us", s.law_budget_us);
  if (control::builtin_mode(name, s.mode)) {
    if (!s.law_library.empty()) {
      c.error("law_library", "'" + name + "' is one of the rig's own laws; it takes no library");
    }
    s.law_name = name;
    return;
  }
  if (name == "fmu") return read_fmu_law(c.sub("fmu"), s, open_law);
  if (control::is_reserved_law_name(name)) {
    c.error(key, "'" + name + "' is a section of [controller], not a law's name");
  }
  const std::string dir = std::filesystem::path(c.file()).parent_path().string();
  const std::string path = control::law_library_path(name, s.law_library, dir);
  if (s.law_library.empty() && !std::filesystem::exists(path)) {
    c.error(key, "'" + name + "' is not one of " + control::builtin_law_list() +
                     ", nor a law in the rig's laws folder (no " + path +
                     "); controller.law_library names a "
                     "law's library");
  }
  s.mode = control::ControlMode::kExternal;
  s.law_name = name;
  s.law_library = path;
  if (!open_law) {
    s.law_unresolved = true;
    if (c.has(name)) c.leave(name);
    return;
  }
  auto law = control::load_law(name, path);
  if (!law) c.error(s.law_library.empty() ? key : "law_library", law.error().message);
  s.law = *law;
  Section keys = c.sub(name);
  read_law_keys(keys, **law, s.law_values[control::slot_of(control::ControlMode::kExternal)],
                &s.law_texts);
  keys.finish();
}

// The sections of the rig's other known laws (a law in its laws folder, or the FMU law) that
// this run does not use: validated as the law declares them, then left aside, so that naming
// another law with --set does not stop on the file's section of the law it replaced. A
// section of no known law stays an unknown key. Without open_law (the plant's process) the
// sections of the laws in the laws folder are left to the controller.
void read_unused_law_sections(Section& c, const control::ControlSettings& s, bool open_law) {
  for (const std::string& name : c.unread()) {
    if (name == s.law_name || control::is_reserved_law_name(name)) continue;
    toml::node* n = c.table().get(name);
    if (n == nullptr || !n->is_table()) continue;
    control::ControlSettings other;
    if (name == "fmu") {
      read_fmu_law(c.sub(name), other, false);
      continue;
    }
    const std::string path = control::law_library_path(name, "", "");
    if (!std::filesystem::exists(path)) continue;
    if (!open_law) {
      c.leave(name);
      continue;
    }
    auto law = control::load_law(name, path);
    if (!law) c.error(name, law.error().message);
    Section keys = c.sub(name);
    read_law_keys(keys, **law, other.law_values[control::slot_of(control::ControlMode::kExternal)]);
    keys.finish();
  }
}

}  // namespace

void read_signal(Section s, control::Signal& g) {
  // "sine" is a multi-sine of one tone, spelled with its own keys.
  enum class Kind { kConstant, kSine, kMultiSine, kTrapezoid, kStep, kChirp };
  Kind kind = g.kind == SignalKind::kMultiSine         ? Kind::kMultiSine
              : g.kind == SignalKind::kSmoothTrapezoid ? Kind::kTrapezoid
              : g.kind == SignalKind::kRateLimitedStep ? Kind::kStep
              : g.kind == SignalKind::kChirp           ? Kind::kChirp
                                                       : Kind::kConstant;
  s.get_choice("kind", kind,
               {{"constant", Kind::kConstant},
                {"sine", Kind::kSine},
                {"multisine", Kind::kMultiSine},
                {"trapezoid", Kind::kTrapezoid},
                {"step", Kind::kStep},
                {"chirp", Kind::kChirp}});
  s.get("offset", g.offset);
  switch (kind) {
    case Kind::kConstant:
      g.kind = SignalKind::kConstant;
      break;
    case Kind::kSine:
      g.kind = SignalKind::kMultiSine;
      g.tone_count = 1;
      s.get("amplitude", g.tones[0].amplitude);
      s.get("frequency_hz", g.tones[0].frequency_hz);
      s.get("phase_rad", g.tones[0].phase_rad);
      break;
    case Kind::kMultiSine:
      g.kind = SignalKind::kMultiSine;
      read_tones(s, g);
      break;
    case Kind::kTrapezoid:
      g.kind = SignalKind::kSmoothTrapezoid;
      s.get("amplitude", g.amplitude);
      s.get("ramp_s", g.ramp_s);
      s.get("hold_s", g.hold_s);
      s.get("period_s", g.period_s);
      break;
    case Kind::kStep:
      g.kind = SignalKind::kRateLimitedStep;
      s.get("amplitude", g.amplitude);
      s.get("start_s", g.start_s);
      s.get("max_rate", g.max_rate);
      break;
    case Kind::kChirp:
      g.kind = SignalKind::kChirp;
      s.get("amplitude", g.amplitude);
      s.get("f0_hz", g.f0_hz);
      s.get("f1_hz", g.f1_hz);
      s.get("duration_s", g.duration_s);
      break;
  }
  s.finish();
}

void read_controller(Section c, control::ControlSettings& s, bool open_law,
                     const WireSettings& wire) {
  read_law(c, s, open_law);
  c.get("u_limit_ma", s.u_limit_ma);
  c.get("load_rate_lambda_rad_per_s", s.load_rate_lambda_rad_per_s);
  // The model is asked of a law that uses it and of the identifier; a law of its own in the
  // other process is that process's to judge.
  const control::LawDescription* used = control::law_in_slot(s.mode, s.law);
  const bool per_axis = c.has("identification") && c.sub("identification").has("per_axis") &&
                        c.sub("identification").table()["per_axis"].value_or(false);
  if (!c.has("theta_initial") &&
      ((used != nullptr && used->needs.model) || control::identifies(s) || per_axis)) {
    c.error("theta_initial", "missing (required by controller.law '" + s.law_name +
                                 "'): the starting estimate theta21..theta42");
  }
  s.identification.model_given = c.has("theta_initial");
  if (s.identification.model_given)
    read_theta(c.sub("theta_initial"), s.identification.theta_initial);
  {
    Section v = c.sub("valve");
    v.get("supply_pressure_pa", s.identification.valve.supply_pressure_pa);
    v.get("tanh_gain_per_m", s.identification.valve.tanh_gain_per_m);
    v.finish();
  }
  // The rig's own laws' keys (all of them: a run can switch to any), and the rig's own keys
  // beside them.
  for (const control::LawDescription& d : control::builtin_laws()) {
    control::ControlMode m{};
    (void)control::builtin_mode(d.name, m);
    Section l = c.sub(d.name);
    read_law_keys(l, d, s.law_values[control::slot_of(m)]);
    if (m == control::ControlMode::kBackstepping)
      l.get("identify_online", s.identify_in_backstepping);
    if (m == control::ControlMode::kAdaptive) read_signal(l.sub("probe"), s.probe);
    l.finish();
  }
  {
    Section t = c.sub("timing");  // the rest of the timing follows from [rig] and [plant]
    t.get("compensate", s.timing.compensate);
    t.finish();
  }
  {
    Section g = c.sub("guard");
    g.get("frozen_samples", s.guard.frozen_samples);
    g.get("max_dropped_run", s.guard.max_dropped_run);
    g.finish();
  }
  read_identification(c.sub("identification"), s.identification);
  wire_laws(c, s, wire);
  wire_axes(c, s, wire);
  read_signal(c.sub("reference"), s.reference);
  read_signal(c.sub("excitation"), s.excitation);
  read_unused_law_sections(c, s, open_law);
  c.finish();
}

}  // namespace hil::rig
