// controller: the controller under test - identification, PID, backstepping or the paper's
// adaptive loop - seeing the plant only through the wire.
#include "controller/controller_loop.hpp"
#include "rig/process_skeleton.hpp"

int main(int argc, char** argv) {
  return hil::rig::process_main(
      argc, argv,
      {"controller", "controller",
       "Controller under test: reads the sensors from the wire each period, runs "
       "identification / PID / backstepping / the adaptive loop, writes the valve current.",
       hil::control::run_controller});
}
