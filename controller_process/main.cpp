// controller: the controller under test - identification, PID, backstepping or the paper's
// adaptive loop - seeing the plant only through the wire.
#include "controller_process/controller_loop.hpp"

int main(int argc, char** argv) { return hil::rig::process_main(argc, argv, hil::control::kRole); }
