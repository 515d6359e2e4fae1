// fmu_describe SO OUT: writes the modelDescription.xml of an FMU binary built with EHS_HIL_FMU
// (its ehs_hil_fmu_model_description()) to OUT. Run by the build (cmake/ehs_hil_fmu.cmake).
#include <cstdio>
#include <dlfcn.h>
#include <fstream>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: fmu_describe FMU_BINARY.so modelDescription.xml\n");
    return 2;
  }
  void* h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
  if (h == nullptr) {
    std::fprintf(stderr, "fmu_describe: cannot load %s: %s\n", argv[1], dlerror());
    return 1;
  }
  using Describe = const char* (*)();
  auto describe = reinterpret_cast<Describe>(dlsym(h, "ehs_hil_fmu_model_description"));
  if (describe == nullptr) {
    std::fprintf(stderr, "fmu_describe: %s has no ehs_hil_fmu_model_description()\n", argv[1]);
    return 1;
  }
  std::ofstream out(argv[2], std::ios::binary);
  out << describe();
  out.close();
  if (!out) {
    std::fprintf(stderr, "fmu_describe: cannot write %s\n", argv[2]);
    return 1;
  }
  return 0;
}
