#pragma once
// What both executables share around their loops: the command line, the run folder, the log,
// the resolved configuration, stop signals, the analog I/O backend and summary sections.
#include <spdlog/spdlog.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "core/expected.hpp"
#include "daq/analog_io.hpp"
#include "daq/dds/dds_bridge.hpp"
#include "daq/reattaching_wire.hpp"
#include "daq/virtual_wire.hpp"
#include "experiment/config.hpp"
#include "rig/json.hpp"
#include "rig/realtime.hpp"

namespace hil::rig {

/// Options common to plant_sim and controller.
struct ProcessOptions {
  std::string config;               ///< experiment TOML
  std::vector<std::string> sets;    ///< --set key=value, in order
  std::string out = "runs/manual";  ///< run folder
  bool strict_rt = false;
  bool lockstep = false;
  double duration_s = -1.0;  ///< < 0: from the file
  bool worker = false;       ///< --worker: cases from stdin, one after another (rig/worker.hpp)
};

/// @nonrt Parses the command line; returns -1 to go on, or the exit code (--help, bad usage).
int parse_command_line(int argc, char** argv, const char* role, const char* description,
                       ProcessOptions& opts);

class WorkerLink;

/// A started process: its configuration, run folder and event log.
struct ProcessContext {
  ExperimentSettings cfg;
  std::string out_dir;
  std::shared_ptr<spdlog::logger> log;
  WorkerLink* worker = nullptr;  ///< a sweep's worker: the run's record goes to it
};

/// @nonrt Loads and validates the configuration (opening what `resolve` says: the process's own
/// FMU or law), prepares the run folder (an error if it cannot be written), opens
/// <out>/<role>.log, writes <out>/config.<role>.toml.
Expected<ProcessContext> start_process(const ProcessOptions& opts, const std::string& role,
                                       Resolve resolve);

/// @nonrt A start refused before the log was open (a bad key, a missing law library): the
/// reason appended to <out>/<role>.log as an error line, so that the run folder holds it.
void record_refusal(const ProcessOptions& opts, const std::string& role, const std::string& reason);

/// @nonrt Installs SIGINT/SIGTERM handlers that only set a flag.
void install_stop_handlers();
/// @rt True once SIGINT or SIGTERM arrived.
bool stop_requested() noexcept;

/// @nonrt Writes text to path; the error names the file.
Expected<void> write_file(const std::string& path, const std::string& text);

/// @nonrt The shared-memory name of this rig's wire.
std::string wire_segment_name(const ExperimentSettings& cfg);

/// The analog I/O of one side: the virtual wire (which also carries liveness and doorbells) or
/// a comedi card.
struct SideIo {
  std::unique_ptr<daq::AnalogIo> io;       ///< the loop's wire, whichever backend it is
  std::unique_ptr<daq::DdsBridge> bridge;  ///< wire.kind = "dds": the far side of io, on DDS
};

/// @nonrt Opens this side's I/O. The plant creates the wire segment; the controller opens it,
/// retrying until rig.attach_timeout_s.
/// On DDS the loop's wire is a private segment and a bridge carries it over the network; the
/// bridge writes the network latency of every sample it receives to <out_dir>/network_<role>.csv.
Expected<SideIo> open_side_io(const ExperimentSettings& cfg, shm::Side side,
                              const std::string& out_dir = "");

/// @nonrt Applies this process's real-time request (normal scheduling in lock-step, pinned
/// and locked either way) and logs every warning; an error only under --strict-rt.
Expected<RtEnvironment> enter_realtime(const ProcessContext& ctx, int core);

/// Telemetry counts for the summary.
struct TelemetryCounts {
  unsigned long long records = 0, lost = 0, lost_events = 0;
};

/// @nonrt The summary head every process writes: role, experiment, mode, seed, exit code.
void json_head(Json& j, const char* role, const ExperimentSettings& cfg, int exit_code);
/// @nonrt The summary sections every process writes after its own: timing, real-time
/// environment, wire counters of its inputs, safe-state events, telemetry.
void json_process_sections(Json& j, const TimingStats& timing, const RtReport& rt,
                           const daq::WireCounters& wire,
                           const std::vector<daq::ChannelSettings>& inputs,
                           unsigned long long safe_events, const TelemetryCounts& telemetry);

/// @nonrt Summary sections.
void json_timing(Json& j, const char* key, const TimingStats& t);
void json_rt(Json& j, const char* key, const RtReport& r);
void json_wire(Json& j, const char* key, const daq::WireCounters& c,
               const std::vector<daq::ChannelSettings>& inputs);

}  // namespace hil::rig
