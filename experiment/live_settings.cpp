#include "experiment/live_settings.hpp"

#include <sstream>

#include "experiment/config.hpp"
#include "experiment/config_sections.hpp"

namespace hil::rig {
namespace {

std::vector<std::string> split(const std::string& key) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(key);
  while (std::getline(in, part, '.')) parts.push_back(part);
  if (!key.empty() && key.back() == '.') parts.emplace_back();
  return parts;
}

LiveSettings::Adc adc_of(const std::vector<daq::ChannelSettings>& channels) {
  LiveSettings::Adc a;
  for (std::size_t i = 0; i < channels.size() && i < daq::kMaxChannels; ++i) {
    a.noise_lsb[i] = channels[i].noise_lsb;
    a.faults[i] = channels[i].faults;
  }
  return a;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// "key = value" as "key=value".
std::string normalized(const std::string& set) {
  const auto eq = set.find('=');
  if (eq == std::string::npos) return trim(set);
  return trim(set.substr(0, eq)) + "=" + trim(set.substr(eq + 1));
}

// Applies one change. wire.noise_lsb is every channel's noise: the resolved file spells each
// channel's own, so the change sets those too (a channel's own noise_lsb set later still wins).
void apply_change(toml::table& root, const std::string& set) {
  const auto eq = set.find('=');
  const std::string key = set.substr(0, eq);
  if (key == "controller.law" || key == "controller.mode") {
    // The law, however the file spells its key (law, or the older mode).
    if (auto* c = root["controller"].as_table()) {
      c->erase("law");
      c->erase("mode");
    }
    apply_override(root, "controller.law" + set.substr(eq));
    return;
  }
  apply_override(root, set);
  if (set.substr(0, eq) != "wire.noise_lsb") return;
  for (const char* dir : {"sensors", "command"}) {
    auto* channels = root["wire"][dir].as_table();
    if (channels == nullptr) continue;
    for (auto&& [name, ch] : *channels) {
      if (ch.is_table()) {
        apply_override(root, std::string("wire.") + dir + "." + std::string(name.str()) +
                                 ".noise_lsb=" + set.substr(eq + 1));
      }
    }
  }
}

}  // namespace

LiveSettings live_settings_of(const ExperimentSettings& cfg) {
  LiveSettings s;
  s.reference = cfg.control.reference;
  s.law_values = cfg.control.law_values;
  s.law_mode = cfg.control.mode;
  s.load = cfg.plant.load;
  s.sensors = adc_of(cfg.wire.sensors);
  s.command = adc_of(cfg.wire.command);
  return s;
}

std::vector<std::string> live_key_patterns(const control::LawDescription* law) {
  // "*" stands for one key component.
  std::vector<std::string> patterns = {"controller.law", "controller.mode", "controller.reference",
                                       "controller.reference.*"};
  for (const control::LawDescription* d : control::held_laws(law)) {
    if (d == nullptr) continue;
    const std::string at = "controller." + std::string(d->name) + ".";
    for (std::size_t i = 0; i < d->keys.size(); ++i) {
      const control::LawKey& k = d->keys[i];
      if (!k.live) continue;
      patterns.push_back(at + k.name);
      // k1..kN all live: also the array k.
      const std::string base = control::key_array_base(k.name);
      int n = 0;
      if (!base.empty() && control::array_keys(*d, base, n) == static_cast<int>(i)) {
        bool all_live = true;
        for (int j = 0; j < n; ++j) all_live = all_live && d->keys[i + j].live;
        if (all_live) patterns.push_back(at + base);
      }
    }
  }
  for (const char* p :
       {"load", "load.*", "wire.noise_lsb", "wire.sensors.*.noise_lsb", "wire.sensors.*.faults",
        "wire.sensors.*.faults.*", "wire.command.*.noise_lsb", "wire.command.*.faults",
        "wire.command.*.faults.*"}) {
    patterns.emplace_back(p);
  }
  return patterns;
}

bool is_live_key(const std::string& key, const control::LawDescription* law) {
  const auto parts = split(key);
  for (const auto& pattern : live_key_patterns(law)) {
    const auto want = split(pattern);
    if (want.size() != parts.size()) continue;
    bool match = true;
    for (std::size_t i = 0; i < want.size() && match; ++i) {
      match = !parts[i].empty() && (want[i] == "*" || want[i] == parts[i]);
    }
    if (match) return true;
  }
  return false;
}

struct LiveConfig::Base {
  toml::table root;
  std::string file;
  const control::LawDescription* law = nullptr;
  std::string law_name;  // the law the run was started with
  Resolve resolved_for = Resolve::kBoth;
  bool law_unresolved = false;       // the law of its own is the other process's (not loaded here)
  std::vector<std::string> sensors;  // the signal table's, in wire order
};

LiveConfig::LiveConfig(std::unique_ptr<Base> base) : base_(std::move(base)) {}
LiveConfig::LiveConfig(LiveConfig&&) noexcept = default;
LiveConfig& LiveConfig::operator=(LiveConfig&&) noexcept = default;
LiveConfig::~LiveConfig() = default;

Expected<LiveConfig> LiveConfig::from(const ExperimentSettings& cfg) {
  try {
    auto base = std::make_unique<Base>();
    base->root = toml::parse(cfg.base_toml, std::string_view(cfg.source_file));
    base->file = cfg.source_file;
    base->law = cfg.control.law;
    base->law_name = cfg.control.law_name;
    base->resolved_for = cfg.resolved_for;
    base->law_unresolved = cfg.control.law_unresolved;
    for (const auto& c : cfg.wire.sensors) base->sensors.push_back(c.name);
    return LiveConfig(std::move(base));
  } catch (const toml::parse_error& e) {
    return fail(cfg.source_file +
                ": the resolved configuration does not parse: " + std::string(e.description()));
  }
}

Expected<LiveSettings> LiveConfig::check(const std::string& set) const {
  const auto eq = set.find('=');
  const std::string key = trim(eq == std::string::npos ? set : set.substr(0, eq));
  if (eq == std::string::npos || key.empty()) {
    return fail("change '" + set + "': expected key=value (e.g. controller.pid.kp=2000)");
  }
  // A key of a law of its own this process did not load (the plant's): the controller, which
  // runs the law, checks it; here it is only carried.
  const bool others_law =
      base_->law_unresolved && key.rfind("controller." + base_->law_name + ".", 0) == 0;
  if (!others_law && !is_live_key(key, base_->law)) {
    std::string keys;
    for (const auto& p : live_key_patterns(base_->law)) keys += (keys.empty() ? "" : ", ") + p;
    return fail("key '" + key + "' cannot change during a run (live keys: " + keys + ")");
  }
  try {
    toml::table root = base_->root;
    for (const auto& c : changes_) apply_change(root, c);
    apply_change(root, normalized(set));
    const ExperimentSettings cfg = resolve_root(root, base_->file, base_->resolved_for);
    // A running controller holds every law of the rig's own and the law of its own it was
    // started with; those it can switch to.
    const bool holds_own = base_->law != nullptr || base_->law_unresolved;
    if (cfg.control.mode == control::ControlMode::kExternal &&
        (!holds_own || cfg.control.law_name != base_->law_name)) {
      return fail("change '" + set + "': the run can switch to " + control::builtin_law_list() +
                  (holds_own ? " or " + base_->law_name : std::string()) +
                  " (a law of its own only if the run was started with it)");
    }
    return live_settings_of(cfg);
  } catch (const ConfigError& e) {
    return fail(e.what());
  } catch (const std::exception& e) {
    return fail("change '" + set + "': " + e.what());
  }
}

const control::LawDescription* LiveConfig::law() const noexcept { return base_->law; }
const std::vector<std::string>& LiveConfig::sensors() const noexcept { return base_->sensors; }

void LiveConfig::commit(const std::string& set) { changes_.push_back(normalized(set)); }

Expected<LiveSettings> LiveConfig::revert_last() {
  if (changes_.empty()) return fail("no live change to undo");
  try {
    toml::table root = base_->root;
    for (std::size_t i = 0; i + 1 < changes_.size(); ++i) apply_change(root, changes_[i]);
    LiveSettings before = live_settings_of(resolve_root(root, base_->file, base_->resolved_for));
    changes_.pop_back();
    return before;
  } catch (const std::exception& e) {
    return fail(std::string("undo: ") + e.what());
  }
}

}  // namespace hil::rig
