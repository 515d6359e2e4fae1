#pragma once
// A recorded run read back, column by column, from any of the rig's formats: an MCAP file of
// the rig's (its CDR channels, read linearly, so that a killed run's file reads to its last
// chunk), an HDF5 file of the rig's, or a CSV with a header line (the rig's, or a real rig's
// log in the layout of docs/recordings.md). Every field read is checked: a file that does not
// parse gives an error naming it and where, never a crash.
#include <cstddef>
#include <string>
#include <vector>

#include "core/expected.hpp"

namespace hil::recording {

struct RecordedColumns {
  std::string path;
  std::string format;  ///< "mcap", "hdf5", "csv"
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;  ///< per column, all the same length
  std::string config_toml;  ///< the configuration recorded with it ("" where none: a CSV)
  std::size_t rows = 0;

  /// The column's index, or -1.
  [[nodiscard]] int column(const std::string& name) const;
};

/// @nonrt Reads a recording by its extension (.mcap, .h5 or .hdf5, .csv).
Expected<RecordedColumns> read_recording(const std::string& path);

Expected<RecordedColumns> read_mcap(const std::string& path);
/// An MCAP file's bytes (path names it in errors).
Expected<RecordedColumns> parse_mcap(const std::string& bytes, const std::string& path);
Expected<RecordedColumns> read_hdf5(const std::string& path);
Expected<RecordedColumns> read_csv(const std::string& path);
/// @nonrt Columns of unequal length (a killed file's last record, cut between its groups) cut
/// to the rows every column has; an error if there are none.
Expected<RecordedColumns> even_columns(RecordedColumns r);

}  // namespace hil::recording
