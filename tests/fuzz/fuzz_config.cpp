// libFuzzer target: the configuration loader on arbitrary experiment text and --set overrides.
// The first line of the input is an override, the rest the experiment file (its plant file is
// the shipped Table 1 plant). Any input must give a value or an Error, never a crash.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "experiment/config.hpp"

namespace {
std::string dir() {
  static const std::string d = [] {
    const auto p =
        std::filesystem::temp_directory_path() / ("hil_fuzz_cfg_" + std::to_string(getpid()));
    std::filesystem::create_directories(p);
    std::filesystem::copy_file(std::string(HIL_SOURCE_DIR) + "/config/plant/table1.toml",
                               p / "table1.toml",
                               std::filesystem::copy_options::overwrite_existing);
    return p.string();
  }();
  return d;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto nl = text.find('\n');
  const std::string set = nl == std::string::npos ? text : text.substr(0, nl);
  const std::string body = nl == std::string::npos ? "" : text.substr(nl + 1);
  const std::string path = dir() + "/exp.toml";
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << "[experiment]\nplant_file = \"table1.toml\"\n" << body;
  }
  auto r = hil::rig::load_experiment(path, {set});
  if (r) {
    // A loaded configuration must also load from its own resolved text.
    std::ofstream(path, std::ios::trunc) << r->resolved_toml;
    (void)hil::rig::load_experiment(path, {});
  }
  return 0;
}
