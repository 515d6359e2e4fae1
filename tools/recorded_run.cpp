#include "tools/recorded_run.hpp"

#include <cmath>
#include <filesystem>

#include "experiment/config.hpp"

namespace hil::tools {

std::string record_in(const std::string& folder_or_file, std::initializer_list<const char*> names) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(folder_or_file)) return folder_or_file;
  for (const char* f : names) {
    if (fs::exists(fs::path(folder_or_file) / f)) return (fs::path(folder_or_file) / f).string();
  }
  return (fs::path(folder_or_file) / *names.begin()).string();
}

std::string command_column_name(const std::string& signal, bool valve) {
  return valve ? "u_ma" : "command_" + signal;
}

Expected<RecordedRun> recorded_run(recording::RecordedColumns columns,
                                   const std::vector<daq::ChannelSettings>& sensors,
                                   const std::vector<daq::ChannelSettings>& commands,
                                   int valve_channel) {
  RecordedRun run;
  const auto& c = columns;
  const auto need = [&c](const std::string& name, const std::string& what) -> Expected<int> {
    const int i = c.column(name);
    if (i < 0) return fail(c.path + ": no column '" + name + "' (" + what + ")");
    return i;
  };
  auto t = need("t_s", "the sample instants");
  if (!t) return t.error();
  if (sensors.size() > daq::kMaxChannels) return fail(c.path + ": more sensors than the wire's");
  std::vector<int> sensor_col;
  std::array<int, control::kSensorChannels> paper{-1, -1, -1, -1, -1};
  for (std::size_t s = 0; s < sensors.size(); ++s) {
    auto i = need(rig::sensor_column(sensors[s].name), "sensor '" + sensors[s].name + "'");
    if (!i) return i.error();
    sensor_col.push_back(*i);
    for (int p = 0; p < control::kSensorChannels; ++p) {
      if (sensors[s].name == rig::kSensorNames[p]) paper[p] = static_cast<int>(s);
    }
  }
  for (std::size_t k = 0; k < commands.size(); ++k) {
    const bool valve = static_cast<int>(k) == valve_channel;
    run.command_column.push_back(c.column(command_column_name(commands[k].name, valve)));
  }
  run.rows.resize(c.rows);
  for (std::size_t n = 0; n < c.rows; ++n) {
    RecordedRow& r = run.rows[n];
    r.t_s = c.values[static_cast<std::size_t>(*t)][n];
    for (std::size_t s = 0; s < sensor_col.size(); ++s) {
      r.frame[s] = c.values[static_cast<std::size_t>(sensor_col[s])][n];
      r.finite = r.finite && std::isfinite(r.frame[s]);
    }
    const auto at = [&r, &paper](int p) { return paper[p] >= 0 ? r.frame[paper[p]] : 0.0; };
    r.m = {at(0), at(1), at(2), at(3), at(4)};
  }
  run.columns = std::move(columns);
  return run;
}

}  // namespace hil::tools
