// plant_sim: the real-time simulator of the valve-controlled symmetric cylinder, one end of the
// rig's wire.
#include "plant_process/plant_loop.hpp"

int main(int argc, char** argv) { return hil::rig::process_main(argc, argv, hil::plant::kRole); }
