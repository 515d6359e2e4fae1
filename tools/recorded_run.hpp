#pragma once
// A recorded run as the controller measured it, row by row: what law_check and replay feed a
// law. From any recording (recording/recording_reader.hpp), by the signal table's names
// (docs/telemetry.md): t_s, each sensor signal's column (the paper's five in theirs,
// sensor_<name> for the others), and the recorded commands (u_ma, command_<name>) where present.
#include <array>
#include <initializer_list>
#include <string>
#include <vector>

#include "controller/control_law.hpp"
#include "daq/analog_channel.hpp"
#include "recording/recording_reader.hpp"

namespace hil::tools {

struct RecordedRow {
  double t_s = 0.0;
  std::array<double, daq::kMaxChannels> frame{};  ///< every sensor signal, in wire order
  control::Measurement m{};                       ///< the paper's five of them (0 where absent)
  bool finite = true;
};

struct RecordedRun {
  recording::RecordedColumns columns;
  std::vector<RecordedRow> rows;
  /// Per command signal of the table (wire order): its recorded column, or -1.
  std::vector<int> command_column;
};

/// @nonrt The rows of a recording for a signal table (valve_channel: the command recorded as
/// u_ma; -1 none); an error names the file and the column the table needs that it lacks.
Expected<RecordedRun> recorded_run(recording::RecordedColumns columns,
                                   const std::vector<daq::ChannelSettings>& sensors,
                                   const std::vector<daq::ChannelSettings>& commands,
                                   int valve_channel);

/// @nonrt A run folder's controller record: the first of `names` that exists in it (a path
/// that is not a folder names the file itself; none there: the first name).
std::string record_in(const std::string& folder_or_file, std::initializer_list<const char*> names);

/// The column a command signal is recorded in: u_ma for the valve current, command_<name>.
std::string command_column_name(const std::string& signal, bool valve);

}  // namespace hil::tools
