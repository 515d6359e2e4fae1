// law_check: a control law run through a recorded run's measurements, offline, as the
// controller runs it (behind ControlLaw, with the run's configuration and the law's keys), under
// the allocation counter and with each of its steps timed. What it reports is what the real-time
// contract asks of a law's step(): no allocation, a step time within the budget, no exception
// and no non-finite current. Exit 0 when the law keeps the contract, 1 when it does not, 2 when
// it cannot be checked (a bad run folder, a law that does not load).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "controller/control_law.hpp"
#include "core/clock.hpp"
#include "experiment/config.hpp"
#include "tools/allocation_counter.hpp"
#include "tools/recorded_run.hpp"

namespace {

using hil::control::ControlLaw;
using hil::control::ControlOutput;
using hil::control::Measurement;
using hil::control::SensorVerdict;

}  // namespace

int main(int argc, char** argv) {
  std::string run, law_name, library, json_path;
  std::vector<std::string> sets;
  CLI::App app{
      "Runs a control law through a recorded run's measurements under the allocation "
      "counter and times each step (the law contract of docs/laws.md)",
      "law_check"};
  app.add_option("--run", run, "A run folder (its config.toml and controller.csv)")->required();
  app.add_option("--law", law_name, "The law's name (controller.law)")->required();
  app.add_option("--law-library", library,
                 "The law's library (controller.law_library; omitted: the rig's laws folder)");
  app.add_option("--set", sets, "Override a key of the run's configuration (repeatable)");
  app.add_option("--json", json_path, "Also write the report as JSON to this file");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  std::vector<std::string> overrides = {"controller.law=\"" + law_name + "\""};
  // A library named on the command line is relative to where it was typed, not to the run.
  if (!library.empty()) {
    overrides.push_back("controller.law_library=\"" + std::filesystem::absolute(library).string() +
                        "\"");
  }
  overrides.insert(overrides.end(), sets.begin(), sets.end());
  auto cfg =
      hil::rig::load_experiment(run + "/config.toml", overrides, hil::rig::Resolve::kController);
  if (!cfg) {
    std::fprintf(stderr, "law_check: %s\n", cfg.error().message.c_str());
    return 2;
  }
  auto columns = hil::recording::read_recording(
      hil::tools::record_in(run, {"controller.csv", "controller.mcap", "controller.h5"}));
  if (!columns) {
    std::fprintf(stderr, "law_check: %s\n", columns.error().message.c_str());
    return 2;
  }
  auto recorded = hil::tools::recorded_run(std::move(*columns), cfg->wire.sensors,
                                           cfg->wire.command, cfg->plant.valve_channel);
  if (!recorded) {
    std::fprintf(stderr, "law_check: %s\n", recorded.error().message.c_str());
    return 2;
  }
  const auto* rows = &recorded->rows;
  const int u_col = recorded->command_column.empty() ? -1 : recorded->command_column[0];
  const auto recorded_u = [&](std::size_t k) {
    return u_col >= 0 ? recorded->columns.values[static_cast<std::size_t>(u_col)][k] : NAN;
  };
  auto law = ControlLaw::create(cfg->control);
  if (!law) {
    std::fprintf(stderr, "law_check: %s\n", law.error().message.c_str());
    return 2;
  }
  law->time_steps_with(&hil::monotonic_ns);

  long threw = 0, safe_after_throw = 0, non_finite = 0, unfit = 0;
  double first_fault_s = -1.0, max_du_ma = 0.0;
  std::vector<double> u(rows->size());  // before the counted region: it allocates nothing
  const std::size_t sensors = cfg->wire.sensors.size();
  const long allocations = hil::tools::allocations_in([&] {
    for (std::size_t k = 0; k < rows->size(); ++k) {
      const hil::tools::RecordedRow& r = (*rows)[k];
      const SensorVerdict verdict =
          r.finite ? SensorVerdict::healthy()
                   : SensorVerdict{hil::control::SensorFault::kNotANumber, false, false};
      if (!r.finite) ++unfit;
      ControlOutput out =
          law->update(r.t_s, r.m, verdict, {}, std::span<const double>(r.frame.data(), sensors));
      law->finish(out);
      u[k] = out.u_ma;
      // A throw leaves the safe state for the rest of the run: it is counted once, and the
      // periods after it as safe ones.
      if (out.law_fault == ControlOutput::LawFault::kThrew) {
        if (first_fault_s < 0.0) first_fault_s = r.t_s;
        threw = 1;
        ++safe_after_throw;
      } else if (out.law_fault == ControlOutput::LawFault::kNonFinite) {
        if (first_fault_s < 0.0) first_fault_s = r.t_s;
        ++non_finite;
      }
    }
  });
  for (std::size_t k = 0; k < rows->size(); ++k) {
    if (std::isfinite(recorded_u(k)))
      max_du_ma = std::max(max_du_ma, std::abs(u[k] - recorded_u(k)));
  }
  const auto& lt = law->law_timing();
  const double mean_us = lt.steps > 0 ? static_cast<double>(lt.total_ns) / lt.steps * 1e-3 : 0.0;
  const double max_us = static_cast<double>(lt.max_ns) * 1e-3;
  const bool ok = allocations == 0 && threw == 0 && non_finite == 0;

  std::printf("law_check: law '%s' over %s (%zu rows, %ld unfit to control with)\n",
              law->law_name(), recorded->columns.path.c_str(), rows->size(), unfit);
  std::printf("  allocations in the loop: %ld\n", allocations);
  std::printf(
      "  step time: mean %.3f us, max %.3f us over %llu steps (budget %.0f us: %llu over)\n",
      mean_us, max_us, static_cast<unsigned long long>(lt.steps), cfg->control.law_budget_us,
      static_cast<unsigned long long>(lt.over_budget));
  if (threw + non_finite == 0) {
    std::printf("  faults: none\n");
  } else {
    std::printf("  faults: %s%ld non-finite currents (the first fault at t = %.3f s)\n",
                threw ? "a throw (the safe state for the rest of the run), " : "", non_finite,
                first_fault_s);
    if (threw) {
      std::printf("  (the exception's own allocation is among the loop's; %ld periods safe)\n",
                  safe_after_throw);
    }
  }
  std::printf("  command against the recorded one: at most %.6g mA apart\n", max_du_ma);
  std::printf("%s\n", ok ? "law_check: the law keeps the contract"
                         : "law_check: the law breaks the contract");
  if (!json_path.empty()) {
    std::ofstream j(json_path);
    j << "{\"law\": \"" << law->law_name() << "\", \"rows\": " << rows->size()
      << ", \"allocations\": " << allocations << ", \"steps\": " << lt.steps
      << ", \"mean_us\": " << mean_us << ", \"max_us\": " << max_us
      << ", \"over_budget\": " << lt.over_budget << ", \"threw\": " << threw
      << ", \"non_finite\": " << non_finite << ", \"first_fault_s\": " << first_fault_s
      << ", \"max_command_difference_ma\": " << max_du_ma << ", \"ok\": " << (ok ? "true" : "false")
      << "}\n";
    if (!j) {
      std::fprintf(stderr, "law_check: cannot write %s\n", json_path.c_str());
      return 2;
    }
  }
  return ok ? 0 : 1;
}
