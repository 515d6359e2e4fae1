#pragma once
// The loader tests' fixture: the adaptive experiment and the default plant file copied into a
// temporary folder of their own, written with one substitution or addition per test
// (tests/test_config.cpp, tests/test_signal_table.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "controller/law_library.hpp"
#include "experiment/config.hpp"

namespace hil::testing {

namespace fs = std::filesystem;
using namespace hil::rig;

inline const std::string kSource = HIL_SOURCE_DIR;
// Channels of the default (the paper's) signal table.
inline constexpr std::size_t kPosition = 0, kVelocity = 1, kLoadPressure = 2;

class ConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hil_config_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    fs::copy_file(kSource + "/config/plant/table1.toml", dir_ / "plant.toml",
                  fs::copy_options::overwrite_existing);
    std::ifstream in(kSource + "/config/experiments/adaptive.toml");
    base_ = std::string(std::istreambuf_iterator<char>(in), {});
    const std::string from = "../plant/table1.toml";
    base_.replace(base_.find(from), from.size(), "plant.toml");
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Writes the adaptive experiment with `replace` substituted for `find` (or appended).
  std::string write(const std::string& find = "", const std::string& replace = "") {
    std::string text = base_;
    if (!find.empty()) {
      const auto pos = text.find(find);
      EXPECT_NE(pos, std::string::npos) << find;
      text.replace(pos, find.size(), replace);
    } else {
      text += replace;
    }
    const auto p = dir_ / "exp.toml";
    std::ofstream(p) << text;
    return p.string();
  }
  static std::string error_of(const Expected<ExperimentSettings>& r) {
    EXPECT_FALSE(r.has_value());
    return r ? "" : r.error().message;
  }
  fs::path dir_;
  std::string base_;
};

}  // namespace hil::testing
