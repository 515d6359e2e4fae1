// plant_sim: the real-time simulator of the valve-controlled symmetric cylinder, one end of the
// rig's wire.
#include "plant_sim/plant_loop.hpp"
#include "rig/process_skeleton.hpp"

int main(int argc, char** argv) {
  return hil::rig::process_main(
      argc, argv,
      {"plant_sim", "plant",
       "Real-time plant simulator: integrates the cylinder model (paper Eq. 1-7, Table 1) each "
       "period, reads the valve current from the wire and writes the sensor signals.",
       hil::plant::run_plant});
}
