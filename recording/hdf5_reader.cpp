// A recording in HDF5 read back (recording/recording_reader.hpp): the datasets its 'columns'
// attribute names, each 1-D, and its configuration.
#include <hdf5.h>
#include <sstream>

#include "recording/recording_reader.hpp"

namespace hil::recording {

Expected<RecordedColumns> read_hdf5(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return fail(path + ": not an HDF5 file HDF5 can open");
  RecordedColumns r;
  r.path = path;
  r.format = "hdf5";
  const auto read_string = [](hid_t object, bool attribute) -> std::string {
    const hid_t type = attribute ? H5Aget_type(object) : H5Dget_type(object);
    std::string s;
    if (type >= 0 && H5Tis_variable_str(type) > 0) {
      // Read as stored (its character set: HDF5 converts none between ASCII and UTF-8).
      char* p = nullptr;
      const herr_t e = attribute ? H5Aread(object, type, &p)
                                 : H5Dread(object, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &p);
      if (e >= 0 && p != nullptr) s = p;
      if (p != nullptr) H5free_memory(p);
    }
    if (type >= 0) H5Tclose(type);
    return s;
  };
  std::string columns;
  if (H5Aexists(f, "columns") > 0) {
    const hid_t a = H5Aopen(f, "columns", H5P_DEFAULT);
    columns = read_string(a, true);
    H5Aclose(a);
  }
  if (columns.empty()) {
    H5Fclose(f);
    return fail(path + ": no 'columns' attribute (not a recording of the rig)");
  }
  std::stringstream ss(columns);
  for (std::string name; std::getline(ss, name, ',');) {
    const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
    if (d < 0) {
      H5Fclose(f);
      return fail(path + ": column '" + name + "' has no dataset");
    }
    const hid_t space = H5Dget_space(d);
    hsize_t n = 0;
    const bool one_d = H5Sget_simple_extent_ndims(space) == 1;
    if (one_d) H5Sget_simple_extent_dims(space, &n, nullptr);
    std::vector<double> v(static_cast<std::size_t>(n));
    const bool ok = one_d && (n == 0 || H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                                v.data()) >= 0);
    H5Sclose(space);
    H5Dclose(d);
    if (!ok) {
      H5Fclose(f);
      return fail(path + ": column '" + name + "' is not a 1-D dataset of numbers");
    }
    r.names.push_back(name);
    r.values.push_back(std::move(v));
  }
  if (H5Lexists(f, "config", H5P_DEFAULT) > 0) {
    const hid_t d = H5Dopen2(f, "config", H5P_DEFAULT);
    r.config_toml = read_string(d, false);
    H5Dclose(d);
  }
  H5Fclose(f);
  return even_columns(std::move(r));
}

}  // namespace hil::recording
