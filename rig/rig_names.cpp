// rig_names: theta's and the phases' names as JSON on stdout (rig/names.hpp), for the build.
#include <cstdio>

#include "rig/names.hpp"

int main() {
  std::printf("%s\n", hil::rig::names_json().c_str());
  return 0;
}
