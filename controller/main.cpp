// controller: the controller under test - identification, PID, backstepping or the paper's
// adaptive loop - seeing the plant only through the wire. The only top-level try.
#include <cstdio>
#include <exception>

#include "controller/controller_loop.hpp"

int main(int argc, char** argv) {
  try {
    hil::rig::ProcessOptions opts;
    const int rc = hil::rig::parse_command_line(
        argc, argv, "controller",
        "Controller under test: reads the sensors from the wire each period, runs "
        "identification / PID / backstepping / the adaptive loop, writes the valve current.",
        opts);
    if (rc >= 0) return rc;
    auto ctx = hil::rig::start_process(opts, "controller");
    if (!ctx) {
      std::fprintf(stderr, "controller: %s\n", ctx.error().message.c_str());
      return 2;
    }
    hil::rig::install_stop_handlers();
    return hil::control::run_controller(*ctx);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "controller: fatal: %s\n", e.what());
    return 1;
  }
}
