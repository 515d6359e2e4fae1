#include "rig/config.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

namespace hil::rig {
namespace {

namespace fs = std::filesystem;

// Thrown inside the loader only; load_experiment() turns it into an Error.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string location(const toml::node& n) {
  const auto& src = n.source();
  if (!src.path) return "";
  return *src.path + ":" + std::to_string(src.begin.line) + ": ";
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// A table being read: every key read is marked; what is left at finish() is unknown.
class Section {
 public:
  Section(toml::table& t, std::string path, std::string file)
      : t_(t), path_(std::move(path)), file_(std::move(file)) {}

  [[nodiscard]] std::string key_path(const std::string& k) const {
    return path_.empty() ? k : path_ + "." + k;
  }
  [[noreturn]] void error(const std::string& k, const std::string& what) const {
    const toml::node* n = t_.get(k);
    std::string loc = n ? location(*n) : "";
    if (loc.empty()) loc = location(t_);
    if (loc.empty()) loc = file_ + ": ";
    throw ConfigError(loc + "key '" + key_path(k) + "': " + what);
  }
  bool has(const std::string& k) const { return t_.contains(k); }

  double number(const std::string& k, double def, double lo = -kInf, double hi = kInf,
                bool lo_open = false) {
    used_.insert(k);
    toml::node* n = t_.get(k);
    if (n == nullptr) {
      t_.insert_or_assign(k, def);
      return def;
    }
    double v;
    if (auto f = n->value_exact<double>()) {
      v = *f;
    } else if (auto i = n->value_exact<int64_t>()) {
      v = static_cast<double>(*i);
    } else {
      error(k, std::string("expected a number, got ") + type_name(*n));
    }
    check_range(k, v, lo, hi, lo_open);
    return v;
  }
  double required_number(const std::string& k, double lo = -kInf, double hi = kInf,
                         bool lo_open = false) {
    if (!has(k)) error(k, "missing (required)");
    return number(k, 0.0, lo, hi, lo_open);
  }
  std::int64_t integer(const std::string& k, std::int64_t def, std::int64_t lo, std::int64_t hi) {
    used_.insert(k);
    toml::node* n = t_.get(k);
    if (n == nullptr) {
      t_.insert_or_assign(k, def);
      return def;
    }
    auto i = n->value_exact<int64_t>();
    if (!i) error(k, std::string("expected an integer, got ") + type_name(*n));
    if (*i < lo || *i > hi) {
      error(k, std::to_string(*i) + " is out of range [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "]");
    }
    return *i;
  }
  bool boolean(const std::string& k, bool def) {
    used_.insert(k);
    toml::node* n = t_.get(k);
    if (n == nullptr) {
      t_.insert_or_assign(k, def);
      return def;
    }
    auto b = n->value_exact<bool>();
    if (!b) error(k, std::string("expected true or false, got ") + type_name(*n));
    return *b;
  }
  std::string string(const std::string& k, const std::string& def) {
    used_.insert(k);
    toml::node* n = t_.get(k);
    if (n == nullptr) {
      t_.insert_or_assign(k, def);
      return def;
    }
    auto s = n->value_exact<std::string>();
    if (!s) error(k, std::string("expected a string, got ") + type_name(*n));
    return *s;
  }
  std::string choice(const std::string& k, const std::string& def,
                     const std::vector<std::string>& allowed) {
    const std::string v = string(k, def);
    for (const auto& a : allowed) {
      if (v == a) return v;
    }
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    error(k, "'" + v + "' is not one of " + list);
  }
  std::vector<double> numbers(const std::string& k, const std::vector<double>& def,
                              std::size_t count, double lo, bool lo_open) {
    used_.insert(k);
    toml::node* n = t_.get(k);
    if (n == nullptr) {
      toml::array a;
      for (double d : def) a.push_back(d);
      t_.insert_or_assign(k, a);
      return def;
    }
    auto* arr = n->as_array();
    if (arr == nullptr || arr->size() != count) {
      error(k, "expected an array of " + std::to_string(count) + " numbers");
    }
    std::vector<double> out;
    for (auto& e : *arr) {
      if (auto f = e.value<double>()) {
        check_range(k, *f, lo, kInf, lo_open);
        out.push_back(*f);
      } else {
        error(k, "expected an array of numbers");
      }
    }
    return out;
  }
  // A sub-table (created if missing, so that defaults appear in the resolved output).
  Section sub(const std::string& k) {
    used_.insert(k);
    toml::node* n = t_.get(k);
    if (n == nullptr) {
      t_.insert_or_assign(k, toml::table{});
      n = t_.get(k);
    }
    if (n->as_table() == nullptr) error(k, std::string("expected a table, got ") + type_name(*n));
    return Section(*n->as_table(), key_path(k), file_);
  }
  toml::array* array_of_tables(const std::string& k) {
    used_.insert(k);
    toml::node* n = t_.get(k);
    if (n == nullptr) return nullptr;
    auto* arr = n->as_array();
    if (arr == nullptr) error(k, "expected an array of tables ([[" + key_path(k) + "]])");
    return arr;
  }
  toml::node* raw(const std::string& k) {
    used_.insert(k);
    return t_.get(k);
  }
  void finish() const {
    for (auto&& [key, node] : t_) {
      const std::string k(key.str());
      if (!used_.count(k)) {
        std::string loc = location(node);
        if (loc.empty()) loc = file_ + ": ";
        throw ConfigError(loc + "unknown key '" + key_path(k) + "'");
      }
    }
  }
  toml::table& table() { return t_; }
  const std::string& file() const { return file_; }

 private:
  static const char* type_name(const toml::node& n) {
    switch (n.type()) {
      case toml::node_type::string: return "a string";
      case toml::node_type::integer: return "an integer";
      case toml::node_type::floating_point: return "a number";
      case toml::node_type::boolean: return "a boolean";
      case toml::node_type::array: return "an array";
      case toml::node_type::table: return "a table";
      default: return "a date or time";
    }
  }
  void check_range(const std::string& k, double v, double lo, double hi, bool lo_open) const {
    const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
    if (!ok) {
      std::ostringstream os;
      os << v << " is out of range " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
      error(k, os.str());
    }
  }
  toml::table& t_;
  std::string path_;
  std::string file_;
  std::set<std::string> used_;
};

// Moves what dst lacks from src into dst (tables recursively); dst's own keys win. Nodes are
// moved, not copied: a copy would lose the file and line that error messages quote.
void fill_missing(toml::table& dst, toml::table& src) {
  for (auto&& [k, v] : src) {
    toml::node* existing = dst.get(k.str());
    if (existing == nullptr) {
      dst.insert(k, std::move(v));
    } else if (existing->is_table() && v.is_table()) {
      fill_missing(*existing->as_table(), *v.as_table());
    }
  }
}

toml::table parse_file(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw ConfigError(os.str());
  }
}

void apply_override(toml::table& root, const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("--set '" + text + "': expected section.key=value");
  }
  const std::string key = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, std::string_view("--set " + key));
  } catch (const toml::parse_error&) {
    // A bare word is a string: --set controller.mode=pid.
    try {
      parsed = toml::parse("v = \"" + value + "\"", std::string_view("--set " + key));
    } catch (const toml::parse_error& e) {
      throw ConfigError("--set '" + text + "': value is not valid TOML: " +
                        std::string(e.description()));
    }
  }
  toml::table* t = &root;
  std::string part;
  std::stringstream ss(key);
  std::vector<std::string> parts;
  while (std::getline(ss, part, '.')) {
    if (part.empty()) throw ConfigError("--set '" + text + "': empty key component");
    parts.push_back(part);
  }
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (n == nullptr) {
      t->insert_or_assign(parts[i], toml::table{});
      n = t->get(parts[i]);
    }
    if (!n->is_table()) throw ConfigError("--set '" + text + "': '" + parts[i] + "' is not a table");
    t = n->as_table();
  }
  t->insert_or_assign(parts.back(), std::move(*parsed.get("v")));
}

daq::ChannelConfig read_channel(Section s, const std::string& name, const std::string& unit,
                                double span, double default_noise, int default_channel) {
  daq::ChannelConfig c;
  c.name = name;
  c.unit = unit;
  c.eng_min = s.number("eng_min", -span);
  c.eng_max = s.number("eng_max", span);
  if (!(c.eng_max > c.eng_min)) s.error("eng_max", "must be greater than eng_min");
  auto r = daq::parse_range(s.choice("range", "pm10v", {"pm10v", "0-10v", "4-20ma"}));
  c.range = *r;
  c.noise_lsb = s.number("noise_lsb", default_noise, 0.0, 1e4);
  c.delay_samples = static_cast<int>(s.integer("delay_samples", 0, 0, 63));
  c.subdevice = static_cast<int>(s.integer("subdevice", -1, -1, 255));
  c.channel = static_cast<int>(s.integer("channel", default_channel, 0, 255));
  c.range_index = static_cast<int>(s.integer("range_index", 0, 0, 255));
  c.aref = s.choice("aref", "ground", {"ground", "common", "diff", "other"});
  if (s.has("faults")) {
    Section f = s.sub("faults");
    auto& x = c.faults;
    x.drop_probability = f.number("drop_probability", 0.0, 0.0, 1.0);
    x.spike_probability = f.number("spike_probability", 0.0, 0.0, 1.0);
    x.spike_lsb = f.number("spike_lsb", 0.0, 0.0, 65535.0);
    x.offset = f.number("offset", 0.0);
    x.drift_per_s = f.number("drift_per_s", 0.0);
    x.freeze_from_s = f.number("freeze_from_s", -1.0, -1.0);
    x.nan_from_s = f.number("nan_from_s", -1.0, -1.0);
    x.saturate_from_s = f.number("saturate_from_s", -1.0, -1.0);
    f.finish();
  }
  s.finish();
  return c;
}

control::Signal read_signal(Section s) {
  using control::SignalKind;
  control::Signal g;
  const std::string kind =
      s.choice("kind", "constant", {"constant", "sine", "multisine", "trapezoid", "step", "chirp"});
  g.offset = s.number("offset", 0.0);
  if (kind == "constant") {
    g.kind = SignalKind::kConstant;
  } else if (kind == "sine") {
    g.kind = SignalKind::kMultiSine;
    g.tone_count = 1;
    g.tones[0] = {s.number("amplitude", 0.0), s.number("frequency_hz", 1.0, 0.0, 1e3),
                  s.number("phase_rad", 0.0)};
  } else if (kind == "multisine") {
    g.kind = SignalKind::kMultiSine;
    toml::node* n = s.raw("tones");
    auto* arr = n ? n->as_array() : nullptr;
    if (arr == nullptr || arr->empty() || arr->size() > control::Signal::kMaxTones) {
      s.error("tones", "expected 1 to 4 tones [amplitude, frequency_hz, phase_rad]");
    }
    for (auto& e : *arr) {
      auto* tone = e.as_array();
      if (tone == nullptr || tone->size() < 2 || tone->size() > 3) {
        s.error("tones", "each tone is [amplitude, frequency_hz] or [amplitude, frequency_hz, phase_rad]");
      }
      std::array<double, 3> v{0, 0, 0};
      for (std::size_t i = 0; i < tone->size(); ++i) {
        auto d = (*tone)[i].value<double>();
        if (!d || !std::isfinite(*d)) s.error("tones", "tone entries must be numbers");
        v[i] = *d;
      }
      if (v[1] < 0.0) s.error("tones", "frequency_hz must be >= 0");
      g.tones[g.tone_count++] = {v[0], v[1], v[2]};
    }
  } else if (kind == "trapezoid") {
    g.kind = SignalKind::kSmoothTrapezoid;
    g.amplitude = s.number("amplitude", 0.0);
    g.ramp_s = s.number("ramp_s", 0.5, 0.0, 1e6, true);
    g.hold_s = s.number("hold_s", 1.0, 0.0);
    g.period_s = s.number("period_s", 4.0, 0.0, 1e6, true);
  } else if (kind == "step") {
    g.kind = SignalKind::kRateLimitedStep;
    g.amplitude = s.number("amplitude", 0.0);
    g.start_s = s.number("start_s", 0.0, 0.0);
    g.max_rate = s.number("max_rate", 0.1, 0.0, 1e6, true);
  } else {
    g.kind = SignalKind::kChirp;
    g.amplitude = s.number("amplitude", 0.0);
    g.f0_hz = s.number("f0_hz", 0.1, 0.0, 1e3);
    g.f1_hz = s.number("f1_hz", 5.0, 0.0, 1e3);
    g.duration_s = s.number("duration_s", 20.0, 0.0, 1e6, true);
  }
  if (auto ok = g.validate(""); !ok) s.error("kind", ok.error().message);
  s.finish();
  return g;
}

void read_plant(Section& p, PlantSettings& out) {
  auto& c = out.params;
  const double pos = 0.0;
  c.spring_stiffness_n_per_m = p.number("spring_stiffness_n_per_m", c.spring_stiffness_n_per_m, pos);
  c.damping_n_s_per_m = p.number("damping_n_s_per_m", c.damping_n_s_per_m, pos);
  c.piston_diameter_m = p.number("piston_diameter_m", c.piston_diameter_m, pos, kInf, true);
  c.rod_diameter_m = p.number("rod_diameter_m", c.rod_diameter_m, pos);
  c.load_mass_kg = p.number("load_mass_kg", c.load_mass_kg, pos, kInf, true);
  c.bulk_modulus_pa = p.number("bulk_modulus_pa", c.bulk_modulus_pa, pos, kInf, true);
  c.discharge_coefficient = p.number("discharge_coefficient", c.discharge_coefficient, pos, 1.0, true);
  c.spool_diameter_m = p.number("spool_diameter_m", c.spool_diameter_m, pos, kInf, true);
  c.supply_pressure_pa = p.number("supply_pressure_pa", c.supply_pressure_pa, pos, kInf, true);
  c.tanh_gain = p.number("tanh_gain", c.tanh_gain, pos, kInf, true);
  c.oil_density_kg_m3 = p.number("oil_density_kg_m3", c.oil_density_kg_m3, pos, kInf, true);
  c.valve_time_constant_s = p.number("valve_time_constant_s", c.valve_time_constant_s, pos, kInf, true);
  c.valve_gain_m_per_ma = p.number("valve_gain_m_per_ma", c.valve_gain_m_per_ma, pos, kInf, true);
  c.leak_gap_width_m = p.number("leak_gap_width_m", c.leak_gap_width_m, pos, kInf, true);
  c.leak_gap_height_m = p.number("leak_gap_height_m", c.leak_gap_height_m, pos, kInf, true);
  c.oil_viscosity_pa_s = p.number("oil_viscosity_pa_s", c.oil_viscosity_pa_s, pos, kInf, true);
  c.leak_length_m = p.number("leak_length_m", c.leak_length_m, pos, kInf, true);
  c.total_volume_m3 = p.number("total_volume_m3", c.total_volume_m3, pos, kInf, true);
  p.number("gravity_m_s2", 9.81, 0.0, 100.0);  // Table 1; F_L is given directly (Table 1: 1000 N)
  if (auto ok = c.validate(); !ok) p.error("rod_diameter_m", ok.error().message);
  out.substeps = static_cast<int>(p.integer("substeps", 1, 1, 1000));
  out.period_s = p.number("period_s", out.period_s, 1e-5, 1.0);
  if (p.has("initial_position_m")) out.initial_position_m = p.number("initial_position_m", 0.0, -10, 10);
  {
    Section l = p.sub("limits");
    auto& lim = out.limits;
    lim.end_stops = l.boolean("end_stops", false);
    lim.stroke_m = l.number("stroke_m", lim.stroke_m, 0.0, 100.0, true);
    lim.stop_stiffness_n_per_m = l.number("stop_stiffness_n_per_m", lim.stop_stiffness_n_per_m, 0.0, kInf, true);
    lim.stop_damping_n_s_per_m = l.number("stop_damping_n_s_per_m", lim.stop_damping_n_s_per_m, 0.0);
    lim.pressure_limit = l.boolean("pressure_limit", false);
    lim.sign_gain_per_m = l.number("sign_gain_per_m", lim.sign_gain_per_m, 0.0, kInf, true);
    l.finish();
  }
  if (auto* arr = p.array_of_tables("changes")) {
    for (auto& e : *arr) {
      auto* t = e.as_table();
      if (t == nullptr) p.error("changes", "expected [[plant.changes]] tables");
      Section ch(*t, p.key_path("changes"), p.file());
      plant::ParameterChange change;
      change.time_s = ch.required_number("time_s", 0.0);
      change.parameter = ch.string("parameter", "");
      change.factor = ch.required_number("factor", 0.0, 1e6, true);
      plant::CylinderParams probe;
      if (auto ok = probe.scale(change.parameter, change.factor); !ok) {
        ch.error("parameter", ok.error().message);
      }
      ch.finish();
      out.changes.push_back(change);
    }
    if (out.changes.size() > plant::PlantSimulator::kMaxChanges) p.error("changes", "at most 8 changes");
  }
  p.finish();
}

void read_controller(Section c, ExperimentConfig& cfg) {
  auto& s = cfg.control;
  const std::string mode =
      c.choice("mode", "adaptive", {"identify", "pid", "backstepping", "adaptive"});
  s.mode = mode == "identify"       ? control::ControlMode::kIdentify
           : mode == "pid"          ? control::ControlMode::kPid
           : mode == "backstepping" ? control::ControlMode::kBackstepping
                                    : control::ControlMode::kAdaptive;
  s.dt_s = cfg.period_s;
  s.u_limit_ma = c.number("u_limit_ma", 10.0, 0.0, 1e3, true);
  s.load_rate_lambda_rad_s = c.number("load_rate_lambda_rad_s", 60.0, 0.0, 1e5, true);
  {
    if (!c.has("theta_initial")) c.error("theta_initial", "missing (required): the starting estimate theta21..theta42");
    Section t = c.sub("theta_initial");
    for (int i = 0; i < kThetaCount; ++i) {
      s.identification.theta_initial[i] = t.required_number(kThetaNames[i]);
      if (s.identification.theta_initial[i] == 0.0) t.error(kThetaNames[i], "must be non-zero");
    }
    t.finish();
  }
  {
    Section v = c.sub("valve");
    s.identification.valve.supply_pressure_pa = v.number("supply_pressure_pa", 2.1e7, 0.0, kInf, true);
    s.identification.valve.tanh_gain = v.number("tanh_gain", 1000.0, 0.0, kInf, true);
    v.finish();
  }
  {
    Section p = c.sub("pid");
    s.pid.kp = p.number("kp", 1000.0, 0.0);
    s.pid.ki = p.number("ki", 0.01, 0.0);
    s.pid.kd = p.number("kd", 10.0, 0.0);
    s.pid.derivative_filter_s = p.number("derivative_filter_s", 0.002, 0.0, 10.0, true);
    p.finish();
  }
  {
    Section b = c.sub("backstepping");
    const auto k = b.numbers("k", {160.0, 160.0, 320.0, 320.0}, 4, 0.0, true);
    for (int i = 0; i < 4; ++i) s.gains[i] = k[i];
    s.identify_in_backstepping = b.boolean("identify_online", false);
    b.finish();
  }
  {
    Section i = c.sub("identification");
    auto& id = s.identification;
    id.method = i.choice("method", "svf", {"svf", "backward_difference"}) == "svf"
                    ? control::DerivativeMethod::kStateVariableFilter
                    : control::DerivativeMethod::kBackwardDifference;
    id.rls.forgetting = i.number("forgetting", 1.0, 0.0, 1.0, true);
    id.rls.initial_covariance = i.number("initial_covariance", 1e4, 0.0, 1e12, true);
    id.rls.max_trace = i.number("max_trace", 1e6, 0.0, 1e15, true);
    if (id.rls.max_trace < id.rls.initial_covariance) i.error("max_trace", "must be >= initial_covariance");
    id.svf_lambda_rad_s = i.number("svf_lambda_rad_s", 30.0, 0.0, 0.5 / cfg.period_s, true);
    id.monitor_every = static_cast<int>(i.integer("monitor_every", 50, 1, 1000000));
    id.trusted_condition = i.number("trusted_condition", 1e9, 1.0);
    id.trusted_min_samples = i.integer("trusted_min_samples", 2000, 0, 1LL << 40);
    id.dt_s = cfg.period_s;
    i.finish();
  }
  s.reference = read_signal(c.sub("reference"));
  s.excitation = read_signal(c.sub("excitation"));
  {
    Section a = c.sub("adaptive");
    s.probe = read_signal(a.sub("probe"));
    a.finish();
  }
  if (auto ok = s.validate(); !ok) c.error("mode", ok.error().message);
  c.finish();
}

void read_wire(Section w, ExperimentConfig& cfg) {
  const std::string kind = w.choice("kind", "virtual", {"virtual", "comedi"});
  cfg.wire.kind = kind == "virtual" ? WireKind::kVirtual : WireKind::kComedi;
  cfg.wire.device = w.string("device", "/dev/comedi0");
  cfg.wire.controller_device = w.string("controller_device", "/dev/comedi1");
  const double noise = w.number("noise_lsb", 1.0, 0.0, 1e4);
  // Default spans: the paper's identification run swings x1 to ~0.19 m (start-up), p_L to
  // ~41 MPa, x2 to ~0.9 m/s, x4 to 1.5e-4 m; none of these clip.
  struct Default {
    const char* unit;
    double span;
  };
  const Default defaults[kSensorCount] = {{"m", 0.25}, {"m/s", 2.0}, {"Pa", 5e7}, {"m", 3e-4},
                                          {"N", 5000.0}};
  Section sensors = w.sub("sensors");
  cfg.wire.sensors.clear();
  for (int i = 0; i < kSensorCount; ++i) {
    cfg.wire.sensors.push_back(
        read_channel(sensors.sub(kSensorNames[i]), kSensorNames[i], defaults[i].unit,
                     defaults[i].span, noise, i));
  }
  sensors.finish();
  Section command = w.sub("command");
  cfg.wire.command = {read_channel(command.sub("valve_current"), "valve_current", "mA", 12.0, noise, 0)};
  command.finish();
  w.finish();
}

}  // namespace

const char* mode_name(RunMode m) noexcept { return m == RunMode::kLockstep ? "lockstep" : "realtime"; }

Expected<ExperimentConfig> load_experiment(const std::string& path,
                                           const std::vector<std::string>& overrides) {
  try {
    if (!fs::exists(path)) throw ConfigError(path + ": no such experiment file");
    toml::table root = parse_file(path);
    ExperimentConfig cfg;
    cfg.source_file = path;
    // The plant file named by the experiment, with the experiment's own [plant] keys on top.
    std::string plant_file;
    if (auto* e = root.get("experiment"); e && e->is_table()) {
      if (auto pf = e->as_table()->get("plant_file"); pf && pf->is_string()) {
        plant_file = *pf->value<std::string>();
      }
    }
    for (const auto& o : overrides) {
      if (o.rfind("experiment.plant_file=", 0) == 0) plant_file = o.substr(22);
    }
    if (plant_file.empty()) {
      throw ConfigError(path + ": key 'experiment.plant_file': missing (required)");
    }
    fs::path pf = plant_file;
    if (pf.is_relative()) pf = fs::path(path).parent_path() / pf;
    if (!fs::exists(pf)) {
      throw ConfigError(path + ": key 'experiment.plant_file': " + pf.string() + " does not exist");
    }
    toml::table plant_root = parse_file(pf.string());
    for (auto&& [k, v] : plant_root) {
      if (k.str() != "plant") {
        throw ConfigError(location(v) + "unknown key '" + std::string(k.str()) +
                          "' (a plant file holds only [plant])");
      }
    }
    toml::table merged = std::move(root);
    fill_missing(merged, plant_root);
    for (const auto& o : overrides) apply_override(merged, o);

    Section top(merged, "", path);
    {
      Section e = top.sub("experiment");
      cfg.name = e.string("name", fs::path(path).stem().string());
      cfg.description = e.string("description", "");
      e.string("plant_file", plant_file);
      cfg.duration_s = e.number("duration_s", 20.0, 0.0, 1e7, true);
      cfg.period_s = e.number("period_s", 1e-3, 1e-5, 1.0);
      cfg.mode = e.choice("mode", "realtime", {"realtime", "lockstep"}) == "lockstep"
                     ? RunMode::kLockstep
                     : RunMode::kRealtime;
      cfg.seed = static_cast<std::uint64_t>(e.integer("seed", 1, 0, std::numeric_limits<int64_t>::max()));
      e.finish();
    }
    {
      Section r = top.sub("rig");
      auto& g = cfg.rig;
      g.instance = r.string("instance", "default");
      for (char ch : g.instance) {
        if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_') {
          r.error("instance", "only letters, digits, '-' and '_'");
        }
      }
      if (g.instance.empty() || g.instance.size() > 64) r.error("instance", "1 to 64 characters");
      g.shm_prefix = r.string("shm_prefix", "ehs-hil");
      g.plant_core = static_cast<int>(r.integer("plant_core", 1, -1, 1023));
      g.controller_core = static_cast<int>(r.integer("controller_core", 0, -1, 1023));
      if (g.plant_core >= 0 && g.plant_core == g.controller_core) {
        r.error("controller_core", "plant and controller must run on different cores (both " +
                                       std::to_string(g.plant_core) + ")");
      }
      g.priority = static_cast<int>(r.integer("priority", 80, 1, 99));
      g.strict_rt = r.boolean("strict_rt", false);
      g.watchdog_periods = static_cast<int>(r.integer("watchdog_periods", 20, 1, 1000000));
      g.attach_timeout_s = r.number("attach_timeout_s", 10.0, 0.0, 3600.0, true);
      g.controller_phase = r.number("controller_phase", 0.5, 0.0, 0.999);
      g.telemetry_decimation = static_cast<int>(r.integer("telemetry_decimation", 1, 1, 1000000));
      r.finish();
    }
    read_wire(top.sub("wire"), cfg);
    if (cfg.wire.kind == WireKind::kComedi && cfg.mode == RunMode::kLockstep) {
      Section w = top.sub("wire");
      w.error("kind", "lock-step needs the virtual wire (a DAQ card cannot pause between samples)");
    }
    cfg.plant.period_s = cfg.period_s;  // the default: both sides on the experiment's period
    {
      Section p = top.sub("plant");
      read_plant(p, cfg.plant);
      // The plant may sample faster, by a whole number of samples per controller period.
      const double ratio = cfg.period_s / cfg.plant.period_s;
      if (cfg.plant.period_s > cfg.period_s * (1 + 1e-9) || std::abs(ratio - std::round(ratio)) > 1e-6) {
        p.error("period_s", "must divide experiment.period_s a whole number of times");
      }
      if (cfg.mode == RunMode::kLockstep && std::round(ratio) != 1.0) {
        p.error("period_s", "lock-step needs the plant and the controller on one period");
      }
    }
    {
      Section l = top.sub("load");
      auto& ld = cfg.plant.load;
      ld.base_n = l.number("base_n", 1000.0);
      ld.amplitude_n = l.number("amplitude_n", 0.0);
      ld.frequency_hz = l.number("frequency_hz", 0.5, 0.0, 1e3);
      ld.step_n = l.number("step_n", 0.0);
      ld.step_time_s = l.number("step_time_s", 0.0, 0.0);
      l.finish();
    }
    read_controller(top.sub("controller"), cfg);
    top.finish();
    // The resolved file must load from wherever it is written (the run folder): point it at
    // the plant file by absolute path. Its own [plant] holds every plant key anyway.
    merged["experiment"].as_table()->insert_or_assign("plant_file", fs::absolute(pf).lexically_normal().string());
    std::ostringstream os;
    os << "# Resolved configuration of experiment '" << cfg.name << "' (from " << path << ")\n"
       << merged << "\n";
    cfg.resolved_toml = os.str();
    return cfg;
  } catch (const ConfigError& e) {
    return fail(e.what());
  } catch (const std::exception& e) {
    return fail(path + ": " + e.what());
  }
}

}  // namespace hil::rig
