// plant_theta: the lumped parameters theta (paper Eq. 7) of the plant an experiment describes,
// as JSON. A sweep over the prior's error starts the estimator from the true theta scaled, and
// an engineer checks what a plant file implies before a run; the physics stays in hil::plant.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "core/theta.hpp"
#include "experiment/config.hpp"

int main(int argc, char** argv) {
  std::string config;
  std::vector<std::string> sets;
  CLI::App app{"Prints the plant's true theta (paper Eq. 7) for an experiment file, as JSON",
               "plant_theta"};
  app.add_option("--config", config, "Experiment file (TOML)")->required();
  app.add_option("--set", sets, "Override a key: section.key=value (repeatable)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  auto cfg = hil::rig::load_experiment(config, sets, hil::rig::Resolve::kPlant);
  if (!cfg) {
    std::fprintf(stderr, "plant_theta: %s\n", cfg.error().message.c_str());
    return 2;
  }
  const hil::Theta theta = cfg->plant.params.theta();
  std::printf("{");
  for (int i = 0; i < hil::kThetaCount; ++i) {
    std::printf("%s\"%s\": %.17g", i ? ", " : "", hil::kThetaNames[i], theta[i]);
  }
  std::printf("}\n");
  return 0;
}
