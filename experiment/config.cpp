// The experiment loader: the experiment file, the plant file it names, --set overrides, then
// one reader per section (experiment/config_*.cpp) and each settings struct's validate().
#include "experiment/config.hpp"

#include <sched.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "experiment/config_sections.hpp"

namespace hil::rig {
namespace {

namespace fs = std::filesystem;

// The plant file an experiment names (after --set), resolved against the experiment's folder;
// it must be a readable regular file that holds only [plant].
fs::path plant_file_path(toml::table& root, const std::string& experiment_path) {
  const std::string where = experiment_path + ": key 'experiment.plant_file': ";
  std::string name;
  if (auto* e = root.get("experiment"); e && e->is_table()) {
    if (auto* pf = e->as_table()->get("plant_file")) {
      auto s = pf->value_exact<std::string>();
      if (!s) throw ConfigError(location(*pf) + "key 'experiment.plant_file': expected a string");
      name = *s;
    }
  }
  if (name.empty()) throw ConfigError(where + "missing (required)");
  fs::path pf = name;
  if (pf.is_relative()) pf = fs::path(experiment_path).parent_path() / pf;
  std::error_code ec;
  if (!fs::exists(pf, ec)) throw ConfigError(where + pf.string() + " does not exist");
  if (!fs::is_regular_file(pf, ec))
    throw ConfigError(where + pf.string() + " is not a regular file");
  if (!std::ifstream(pf)) throw ConfigError(where + pf.string() + " cannot be read");
  return pf;
}

toml::table parse_plant_file(const fs::path& pf) {
  toml::table plant_root = parse_file(pf.string());
  for (auto&& [k, v] : plant_root) {
    if (k.str() != "plant") {
      throw ConfigError(location(v) + "unknown key '" + std::string(k.str()) +
                        "' (a plant file holds only [plant])");
    }
  }
  if (!plant_root.get_as<toml::table>("plant")) {
    throw ConfigError(pf.string() +
                      ": no [plant] table (a plant file holds the plant's parameters)");
  }
  return plant_root;
}

std::vector<int> allowed_cores() {
  std::vector<int> cores;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) != 0) return cores;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) cores.push_back(c);
  }
  return cores;
}

}  // namespace

std::string available_cores_text() {
  std::ostringstream text;
  const auto cores = allowed_cores();
  for (std::size_t i = 0; i < cores.size(); ++i) {
    std::size_t j = i;  // the end of a run of consecutive cores
    while (j + 1 < cores.size() && cores[j + 1] == cores[j] + 1) ++j;
    text << (i == 0 ? "" : ",") << cores[i];
    if (j > i) text << "-" << cores[j];
    i = j;
  }
  return text.str();
}

const char* mode_name(RunMode m) noexcept {
  return m == RunMode::kLockstep ? "lockstep" : "realtime";
}

void read_experiment(Section e, ExperimentSettings& cfg) {
  e.get("name", cfg.name);
  e.get("description", cfg.description);
  std::string plant_file;
  e.get("plant_file", plant_file);  // read before the sections; marked here
  e.get("duration_s", cfg.duration_s);
  e.get("steady_from_s", cfg.steady_from_s);
  e.get("period_s", cfg.period_s);
  e.get_choice("mode", cfg.mode,
               {{"realtime", RunMode::kRealtime}, {"lockstep", RunMode::kLockstep}});
  e.get("seed", cfg.seed);
  e.finish();
}

void read_rig(Section r, RigSettings& g) {
  r.get("instance", g.instance);
  r.get("shm_prefix", g.shm_prefix);
  r.get("plant_core", g.plant_core);
  r.get("controller_core", g.controller_core);
  r.get("priority", g.priority);
  r.get("strict_rt", g.strict_rt);
  r.get("watchdog_periods", g.watchdog_periods);
  r.get("attach_timeout_s", g.attach_timeout_s);
  r.get("controller_phase", g.controller_phase);
  r.get("telemetry_decimation", g.telemetry_decimation);
  r.get("scope_decimation", g.scope_decimation);
  r.get("spin_us", g.spin_us);
  r.get_strings("recordings", g.recordings);
  r.get("mcap_compression", g.mcap_compression);
  r.finish();
}

Expected<void> RigSettings::validate() const {
  Checks c("rig");
  bool name_ok = !instance.empty() && instance.size() <= 64;
  for (char ch : instance) {
    name_ok = name_ok && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_');
  }
  c.that(name_ok, "instance", "1 to 64 letters, digits, '-' and '_'");
  const auto cores = allowed_cores();
  for (const auto& [key, core] :
       {std::pair{"plant_core", plant_core}, {"controller_core", controller_core}}) {
    const bool allowed = core == -1 || std::find(cores.begin(), cores.end(), core) != cores.end();
    c.that(allowed, key,
           "core " + std::to_string(core) +
               " does not exist or is not available to this process "
               "(available: " +
               available_cores_text() + "; -1: not pinned)");
  }
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    const auto& f = recordings[i];
    c.that(f == "csv" || f == "mcap" || f == "hdf5", "recordings",
           "'" + f + "' is not a format: \"csv\", \"mcap\" or \"hdf5\"");
    c.that(std::find(recordings.begin(), recordings.begin() + static_cast<long>(i), f) ==
               recordings.begin() + static_cast<long>(i),
           "recordings", "'" + f + "' is named twice");
  }
  c.that(mcap_compression == "zstd" || mcap_compression == "none", "mcap_compression",
         "\"zstd\" or \"none\", not '" + mcap_compression + "'");
  c.that(
      plant_core < 0 || plant_core != controller_core, "controller_core",
      "plant and controller must run on different cores (both " + std::to_string(plant_core) + ")");
  return c.range("priority", priority, 1, 99)
      .range("watchdog_periods", watchdog_periods, 1, 1e6)
      .range_open_low("attach_timeout_s", attach_timeout_s, 0.0, 3600.0)
      .range("controller_phase", controller_phase, 0.0, 0.999)
      .range("telemetry_decimation", telemetry_decimation, 1, 1e6)
      .range("scope_decimation", scope_decimation, 0, 1e6)
      .range("spin_us", spin_us, 0.0, 1e4)
      .result();
}

Expected<void> ExperimentSettings::validate() const {
  Checks c("experiment");
  c.range_open_low("duration_s", duration_s, 0.0, 1e7)
      .range("steady_from_s", steady_from_s, 0.0, 1e7)
      .range("period_s", period_s, 1e-5, 1.0)
      .that(seed <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()), "seed",
            "must fit a TOML integer");
  c.nested(rig.validate())
      .nested(wire.validate())
      .nested(plant.validate())
      .nested(control.validate());
  if (!c.result()) return c.result();
  // How the sections fit together.
  const double ratio = period_s / plant.period_s;
  return Checks("")
      .that(!(wire.kind == WireKind::kComedi && mode == RunMode::kLockstep), "wire.kind",
            "lock-step needs the virtual wire (a DAQ card cannot pause between samples)")
      .that(!(wire.kind == WireKind::kDds && mode == RunMode::kLockstep), "wire.kind",
            "lock-step needs the virtual wire (a network does not pause between samples)")
      .that(wire.sync != SyncMode::kTriggered || wire.trigger_delay_us < period_s * 1e6,
            "wire.trigger_delay_us", "must be shorter than experiment.period_s")
      .that(plant.period_s <= period_s * (1 + 1e-9) && std::abs(ratio - std::round(ratio)) <= 1e-6,
            "plant.period_s", "must divide experiment.period_s a whole number of times")
      .that(mode != RunMode::kLockstep || std::round(ratio) == 1.0, "plant.period_s",
            "lock-step needs the plant and the controller on one period")
      .result();
}

ExperimentSettings resolve_root(toml::table& root, const std::string& path, Resolve resolve) {
  ExperimentSettings cfg;
  cfg.source_file = path;
  cfg.resolved_for = resolve;
  cfg.name = fs::path(path).stem().string();
  Section top(root, "", path);
  read_experiment(top.sub("experiment"), cfg);
  read_rig(top.sub("rig"), cfg.rig);
  cfg.plant.period_s = cfg.period_s;  // the default: both sides on the experiment's period
  {
    Section plant = top.sub("plant");
    read_plant(plant, cfg.plant);
    read_load(top.sub("load"), cfg.plant.load);
    read_signal_table(top, cfg.wire, cfg.plant);
    read_wire(top.sub("wire"), cfg.wire);
    if (cfg.plant.model == plant::PlantModelKind::kFmu && opens_plant(resolve)) {
      open_plant_fmu(plant, cfg.plant);
    }
  }
  cfg.control.dt_s = cfg.period_s;
  cfg.control.identification.dt_s = cfg.period_s;
  read_controller(top.sub("controller"), cfg.control, opens_law(resolve), cfg.wire);
  top.finish();
  // The controller's own card: each measured signal's noise and quantisation (1 LSB of 16 bits
  // over its span, uniform: LSB^2 / 12), which the identifier takes out of its sums; measurement
  // i is the table's sensor named kSensorNames[i].
  for (std::size_t i = 0; i < cfg.control.identification.sensor_noise_rms.size(); ++i) {
    for (const daq::ChannelSettings& ch : cfg.wire.sensors) {
      if (ch.name == kSensorNames[i])
        cfg.control.identification.sensor_noise_rms[i] = noise_rms(ch);
    }
  }
  // What the controller knows of the loop's timing (ControllerTiming, the one derivation).
  cfg.control.timing = ControllerTiming::of(cfg).loop;
  check(cfg.validate(), root, path);
  return cfg;
}

double noise_rms(const daq::ChannelSettings& ch) {
  const double lsb = (ch.eng_max - ch.eng_min) / static_cast<double>(daq::kMaxData16);
  return std::sqrt(ch.noise_lsb * ch.noise_lsb * lsb * lsb + lsb * lsb / 12.0);
}

namespace {

// [[schedule]]: each entry's change is validated on top of the ones before it (in time order)
// by the same resolution a live change goes through; the entries go back into the resolved
// file sorted.
void read_schedule(toml::array& entries, const std::string& path, ExperimentSettings& cfg,
                   toml::table& root) {
  struct Entry {
    double time_s;
    std::string set;
  };
  std::vector<Entry> list;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    auto* t = entries[i].as_table();
    const std::string key = "schedule[" + std::to_string(i) + "]";
    if (t == nullptr)
      throw ConfigError(location(entries[i]) + "key 'schedule': expected [[schedule]] tables");
    Section s(*t, key, path);
    Entry e{0.0, {}};
    s.require("time_s", e.time_s);
    s.require("set", e.set);
    s.finish();
    if (!(e.time_s >= 0.0 && e.time_s <= 1e7)) s.error("time_s", "must be in [0, 1e7] s");
    list.push_back(std::move(e));
  }
  std::stable_sort(list.begin(), list.end(),
                   [](const Entry& a, const Entry& b) { return a.time_s < b.time_s; });
  auto live = LiveConfig::from(cfg);
  if (!live) throw ConfigError(live.error().message);
  toml::array sorted;
  for (const auto& e : list) {
    auto changed = live->check(e.set);
    if (!changed) {
      throw ConfigError(path + ": [[schedule]] at time_s = " + std::to_string(e.time_s) +
                        ", set = '" + e.set + "': " + changed.error().message);
    }
    live->commit(e.set);
    const std::string& set = live->changes().back();  // as the live path spells it
    cfg.schedule.push_back({e.time_s, set, *changed});
    sorted.push_back(toml::table{{"time_s", e.time_s}, {"set", set}});
  }
  if (!sorted.empty()) root.insert_or_assign("schedule", std::move(sorted));
}

// Whether an override names the law (controller.law or its older spelling controller.mode).
bool overrides_law(const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) {
    const std::string key = o.substr(0, o.find('='));
    if (key == "controller.law" || key == "controller.mode") return true;
  }
  return false;
}

}  // namespace

Expected<ExperimentSettings> load_experiment(const std::string& path,
                                             const std::vector<std::string>& overrides,
                                             Resolve resolve) {
  try {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw ConfigError(path + ": no such experiment file");
    if (!fs::is_regular_file(path, ec)) throw ConfigError(path + ": not a regular file");
    toml::table root = parse_file(path);
    // The schedule is resolved after the rest, on top of it.
    toml::array schedule;
    if (auto* s = root.get("schedule")) {
      if (!s->is_array())
        throw ConfigError(location(*s) + "key 'schedule': expected [[schedule]] tables");
      schedule = *s->as_array();
      root.erase("schedule");
    }
    // --set goes on top of the file, so that it may name another plant file too; the plant
    // file then fills in only what the experiment (and --set) leave open.
    // A --set of the law replaces the file's choice whichever spelling the file used, and the
    // library that went with it (unless a --set names one too).
    if (overrides_law(overrides)) {
      if (auto* c = root["controller"].as_table()) {
        c->erase("law");
        c->erase("mode");
        c->erase("law_library");
      }
    }
    for (const auto& o : overrides) apply_override(root, o);
    const fs::path pf = plant_file_path(root, path);
    toml::table plant_root = parse_plant_file(pf);
    fill_missing(root, plant_root);
    ExperimentSettings cfg = resolve_root(root, path, resolve);
    // The resolved file must load from wherever it is written (the run folder): point it at
    // the plant file by absolute path. Its own [plant] holds every plant key anyway.
    root["experiment"].as_table()->insert_or_assign("plant_file",
                                                    fs::absolute(pf).lexically_normal().string());
    std::ostringstream base;
    base << root;
    cfg.base_toml = base.str();
    read_schedule(schedule, path, cfg, root);
    std::ostringstream os;
    os << "# Resolved configuration of experiment '" << cfg.name << "' (from " << path << ")\n"
       << root << "\n";
    cfg.resolved_toml = os.str();
    return cfg;
  } catch (const ConfigError& e) {
    return fail(e.what());
  } catch (const std::exception& e) {
    return fail(path + ": " + e.what());
  }
}

}  // namespace hil::rig
