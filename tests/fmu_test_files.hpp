#pragma once
// FMU files for the FMI tests: the rig's cylinder FMU, archives edited from it to break one rule
// each, and what opening one says (tests/test_fmi.cpp, tests/test_rig_fmus.cpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>
#include <stdlib.h>
#include <string>
#include <zip.h>

#include "fmi/fmu.hpp"
#include "plant_fmu/fmu_plant.hpp"

namespace hil::testing {

inline const std::string kFmus = std::string(HIL_BIN_DIR) + "/../fmus";
inline const std::string kCylinder = kFmus + "/ehs_cylinder.fmu";

class TempDir {
 public:
  TempDir() {
    std::string t = (std::filesystem::temp_directory_path() / "hil_fmi_XXXXXX").string();
    dir_ = mkdtemp(t.data());
  }
  ~TempDir() { std::filesystem::remove_all(dir_); }
  [[nodiscard]] std::string operator/(const std::string& f) const { return dir_ + "/" + f; }

 private:
  std::string dir_;
};

inline std::map<std::string, std::string> entries_of(const std::string& path) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY, &err);
  std::map<std::string, std::string> out;
  if (z == nullptr) return out;
  for (zip_int64_t i = 0; i < zip_get_num_entries(z, 0); ++i) {
    zip_stat_t st;
    zip_stat_index(z, static_cast<zip_uint64_t>(i), 0, &st);
    std::string bytes(st.size, '\0');
    zip_file_t* f = zip_fopen_index(z, static_cast<zip_uint64_t>(i), 0);
    if (st.size > 0) zip_fread(f, bytes.data(), st.size);
    zip_fclose(f);
    out[st.name] = bytes;
  }
  zip_discard(z);
  return out;
}

inline void write_zip(const std::string& path, const std::map<std::string, std::string>& entries) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  ASSERT_NE(z, nullptr);
  for (const auto& [name, bytes] : entries) {
    if (!name.empty() && name.back() == '/') {
      zip_dir_add(z, name.c_str(), 0);
      continue;
    }
    // zip_close reads the buffer: the map outlives it.
    zip_source_t* s = zip_source_buffer(z, bytes.data(), bytes.size(), 0);
    ASSERT_GE(zip_file_add(z, name.c_str(), s, ZIP_FL_OVERWRITE), 0);
  }
  ASSERT_EQ(zip_close(z), 0);
}

// The cylinder's FMU with its entries changed by edit (an entry set to nullopt is removed).
inline std::string edited_cylinder(
    const TempDir& tmp, const std::string& name,
    const std::function<void(std::map<std::string, std::string>&)>& edit) {
  auto e = entries_of(kCylinder);
  edit(e);
  const std::string path = tmp / name;
  write_zip(path, e);
  return path;
}

inline void replace(std::string& s, const std::string& from, const std::string& to) {
  const auto i = s.find(from);
  ASSERT_NE(i, std::string::npos) << from;
  s.replace(i, from.size(), to);
}

inline std::string open_error(const std::string& path) {
  auto f = fmi::Fmu::open(path);
  if (f) {
    auto in = fmi::FmuInstance::create(*f, "test");
    return in ? std::string() : in.error().message;
  }
  return f.error().message;
}

inline plant::RigPlantSide rig_side() {
  plant::RigPlantSide r;
  r.period_s = 1e-3;
  return r;
}

}  // namespace hil::testing
