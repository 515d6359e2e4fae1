// plant_sim: the real-time simulator of the valve-controlled symmetric cylinder, one end of the
// rig's wire. Wires the parts together; the only top-level try.
#include <cstdio>
#include <exception>

#include "plant_sim/plant_loop.hpp"

int main(int argc, char** argv) {
  try {
    hil::rig::ProcessOptions opts;
    const int rc = hil::rig::parse_command_line(
        argc, argv, "plant_sim",
        "Real-time plant simulator: integrates the cylinder model (paper Eq. 1-7, Table 1) each "
        "period, reads the valve current from the wire and writes the sensor signals.",
        opts);
    if (rc >= 0) return rc;
    auto ctx = hil::rig::start_process(opts, "plant");
    if (!ctx) {
      std::fprintf(stderr, "plant_sim: %s\n", ctx.error().message.c_str());
      return 2;
    }
    hil::rig::install_stop_handlers();
    return hil::plant::run_plant(*ctx);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plant_sim: fatal: %s\n", e.what());
    return 1;
  }
}
