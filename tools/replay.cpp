// replay: a control law run offline through a recording's sensor values at their recorded
// instants, without the plant, as the controller runs it (behind ControlLaw, with the
// recording's configuration and the law's keys); it writes the commands the law computes
// beside the recorded ones, their difference and the law's own signals (replay.csv), and a
// summary (replay_summary.json). On the rig's own lock-step recording of the same law the
// difference is zero, bit for bit, from an MCAP or HDF5 recording (full doubles; a CSV's
// printed digits are not the values the loop had). What is not replayed: the sensor guard's
// verdicts beyond a non-finite value (it judged ADC codes, which a recording does not keep),
// the scheduled and live changes, and held samples of a real-time run (each row is stepped).
// Exit 0 when it ran, 1 when the law faulted, 2 when it could not run (an error names why).
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "controller/control_law.hpp"
#include "experiment/config.hpp"
#include "tools/recorded_run.hpp"

namespace {

namespace fs = std::filesystem;
using hil::control::ControlLaw;
using hil::control::ControlOutput;
using hil::control::SensorVerdict;

int refuse(const std::string& why) {
  std::fprintf(stderr, "replay: %s\n", why.c_str());
  return 2;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct CommandFigures {
  std::string name, column;
  bool recorded = false;
  double max_abs_difference = 0.0;
  std::size_t identical = 0, compared = 0;
};

}  // namespace

int main(int argc, char** argv) {
  std::string recording, law_name, library, config, out;
  std::vector<std::string> sets;
  CLI::App app{
      "Runs a control law through a recording's sensor values at their recorded instants, "
      "without the plant, and writes its commands beside the recorded ones (docs/recordings.md)",
      "replay"};
  app.add_option("--recording", recording,
                 "A recording (.mcap, .h5, .csv) or a run folder (its controller.mcap, .h5 or "
                 ".csv)")
      ->required();
  app.add_option("--law", law_name, "The law's name (controller.law)")->required();
  app.add_option("--law-library", library, "The law's library (controller.law_library)");
  app.add_option("--config", config,
                 "The experiment (its signal table and the law's keys); omitted: the one "
                 "recorded with the recording, else the run folder's config.toml");
  app.add_option("--set", sets, "Override a key of the configuration (repeatable)");
  app.add_option("--out", out, "The folder for replay.csv and replay_summary.json")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  // A run folder's record with the loop's own values first: MCAP, HDF5, then the CSV.
  const std::string file =
      hil::tools::record_in(recording, {"controller.mcap", "controller.h5", "controller.csv"});
  auto columns = hil::recording::read_recording(file);
  if (!columns) return refuse(columns.error().message);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return refuse("cannot make the folder " + out + ": " + ec.message());
  if (config.empty()) {
    if (!columns->config_toml.empty()) {
      config = (fs::path(out) / "config.recorded.toml").string();
      std::ofstream f(config);
      f << columns->config_toml;
      if (!f) return refuse("cannot write " + config);
    } else if (fs::exists(fs::path(file).parent_path() / "config.toml")) {
      config = (fs::path(file).parent_path() / "config.toml").string();
    } else {
      return refuse(file +
                    " carries no configuration and has no config.toml beside it: give "
                    "--config EXPERIMENT (its signal table names the columns)");
    }
  }
  std::vector<std::string> overrides = {"controller.law=\"" + law_name + "\""};
  if (!library.empty()) {
    overrides.push_back("controller.law_library=\"" + fs::absolute(library).string() + "\"");
  }
  overrides.insert(overrides.end(), sets.begin(), sets.end());
  auto cfg = hil::rig::load_experiment(config, overrides, hil::rig::Resolve::kController);
  if (!cfg) return refuse(cfg.error().message);
  auto run = hil::tools::recorded_run(std::move(*columns), cfg->wire.sensors, cfg->wire.command,
                                      cfg->plant.valve_channel);
  if (!run) return refuse(run.error().message);
  auto law = ControlLaw::create(cfg->control);
  if (!law) return refuse(law.error().message);

  const auto& commands = cfg->wire.command;
  const auto signal_names = law->signal_names();
  std::vector<CommandFigures> figures;
  for (std::size_t c = 0; c < commands.size(); ++c) {
    const bool valve = static_cast<int>(c) == cfg->plant.valve_channel;
    figures.push_back({commands[c].name, hil::tools::command_column_name(commands[c].name, valve),
                       run->command_column[c] >= 0});
  }
  const std::string csv_path = (fs::path(out) / "replay.csv").string();
  std::FILE* csv = std::fopen(csv_path.c_str(), "w");
  if (csv == nullptr) return refuse("cannot write " + csv_path);
  std::fputs("t_s", csv);
  for (const auto& f : figures) {
    std::fprintf(csv, ",recorded_%s,replayed_%s,difference_%s", f.column.c_str(), f.column.c_str(),
                 f.column.c_str());
  }
  std::fputs(",phase", csv);
  for (const char* s : signal_names) std::fprintf(csv, ",law_%s", s);
  std::fputc('\n', csv);

  long faults = 0;
  double first_fault_s = -1.0;
  const std::size_t sensors = cfg->wire.sensors.size();
  for (std::size_t k = 0; k < run->rows.size(); ++k) {
    const hil::tools::RecordedRow& r = run->rows[k];
    const SensorVerdict verdict =
        r.finite ? SensorVerdict::healthy()
                 : SensorVerdict{hil::control::SensorFault::kNotANumber, false, false};
    ControlOutput o =
        law->update(r.t_s, r.m, verdict, {}, std::span<const double>(r.frame.data(), sensors));
    law->finish(o);
    if (o.law_fault != ControlOutput::LawFault::kNone) {
      if (first_fault_s < 0.0) first_fault_s = r.t_s;
      ++faults;
    }
    std::fprintf(csv, "%.9f", r.t_s);
    for (std::size_t c = 0; c < figures.size(); ++c) {
      CommandFigures& f = figures[c];
      const double replayed = o.commands[c];
      const double recorded =
          f.recorded ? run->columns.values[static_cast<std::size_t>(run->command_column[c])][k]
                     : NAN;
      const double d = replayed - recorded;
      if (f.recorded && !std::isnan(recorded)) {
        ++f.compared;
        f.identical += same_bits(replayed, recorded) ? 1 : 0;
        if (std::isfinite(d)) f.max_abs_difference = std::max(f.max_abs_difference, std::abs(d));
      }
      std::fprintf(csv, ",%.17g,%.17g,%.17g", recorded, replayed, d);
    }
    std::fprintf(csv, ",%d", static_cast<int>(o.phase));
    for (std::size_t s = 0; s < signal_names.size(); ++s) std::fprintf(csv, ",%.17g", o.signals[s]);
    std::fputc('\n', csv);
  }
  const bool written = std::ferror(csv) == 0;
  if (std::fclose(csv) != 0 || !written) return refuse("cannot write " + csv_path);

  const std::string summary_path = (fs::path(out) / "replay_summary.json").string();
  std::ofstream j(summary_path);
  j << "{\"law\": \"" << law->law_name() << "\", \"recording\": \"" << run->columns.path
    << "\", \"format\": \"" << run->columns.format << "\", \"rows\": " << run->rows.size()
    << ", \"faults\": " << faults << ", \"first_fault_s\": " << first_fault_s
    << ", \"commands\": {";
  std::printf("replay: law '%s' through %s (%s, %zu rows)\n", law->law_name(),
              run->columns.path.c_str(), run->columns.format.c_str(), run->rows.size());
  for (std::size_t c = 0; c < figures.size(); ++c) {
    const auto& f = figures[c];
    char max[32];
    std::snprintf(max, sizeof max, "%.17g", f.max_abs_difference);
    j << (c > 0 ? ", " : "") << "\"" << f.name << "\": {\"column\": \"" << f.column
      << "\", \"recorded\": " << (f.recorded ? "true" : "false") << ", \"compared\": " << f.compared
      << ", \"identical\": " << f.identical << ", \"max_abs_difference\": " << max << "}";
    if (f.recorded) {
      std::printf("  %s: %zu of %zu commands bit for bit the recorded ones, at most %.6g apart\n",
                  f.column.c_str(), f.identical, f.compared, f.max_abs_difference);
    } else {
      std::printf("  %s: not in the recording (replayed only)\n", f.column.c_str());
    }
  }
  j << "}}\n";
  if (!j) return refuse("cannot write " + summary_path);
  if (faults > 0) {
    std::printf("  the law faulted %ld times, first at t = %.3f s\n", faults, first_fault_s);
  }
  std::printf("replay: %s\n", csv_path.c_str());
  return faults > 0 ? 1 : 0;
}
