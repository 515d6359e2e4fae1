#pragma once
// The one start-up and shut-down sequence of both executables: parse the command line, load
// the configuration, open the side's I/O, open the recorder, enter real time, run the loop,
// stop the recorder, write <role>_summary.json. Each failure is logged and maps to exit 2.
// A process supplies only its loop (a SideLoop) and how to build it.
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/clock.hpp"
#include "daq/analog_io.hpp"
#include "recording/memory_record.hpp"
#include "rig/console.hpp"
#include "rig/json.hpp"
#include "rig/live_inbox.hpp"
#include "rig/process.hpp"
#include "rig/realtime.hpp"
#include "rig/recorder.hpp"

namespace hil::rig {

/// What a process's loop offers the skeleton.
class SideLoop {
 public:
  virtual ~SideLoop() = default;
  /// The loop, until the run ends or a stop is requested; returns the exit code.
  virtual int run() = 0;
  /// @nonrt The process's own summary sections (after the common head).
  virtual void summarize(Json& j) const = 0;
  [[nodiscard]] virtual const TimingStats& stats() const = 0;
  [[nodiscard]] virtual std::uint64_t safe_events() const = 0;
  /// Where the loop takes its scheduled and live changes from (the console feeds it).
  virtual LiveInbox& inbox() = 0;
  /// @nonrt After run(): why a run that reached its end is still not a good one ("" if it is),
  /// logged as the process's error so that the launcher and the sweep report it.
  [[nodiscard]] virtual std::string ending() const { return ""; }
};

/// One executable: its name, help text and body.
struct ProcessRole {
  const char* exe;          ///< "plant_sim"
  const char* role;         ///< "plant": names the log, the summary, the resolved config
  const char* description;  ///< --help text
  int (*run)(ProcessContext& ctx);
  Resolve resolve;  ///< what of the experiment the process opens (its own part)
};

/// @nonrt main() of both executables: command line, configuration, stop handlers, then the
/// role's body; the only top-level try.
int process_main(int argc, char** argv, const ProcessRole& role);

/// How a side records its telemetry.
template <typename Record>
struct TelemetrySpec {
  const char* csv_name;  ///< "plant.csv"
  const char* header;
  void (*format)(std::FILE*, const Record&);
  void (*values)(ScopeFrame&, const Record&);  ///< the same fields as numbers, for the scope
  /// The recordings' view of the same fields (rig.recordings): their words, the fixed fields'
  /// types, each column's signal group.
  void (*words)(recording::RecordWords&, const Record&) = nullptr;
  std::vector<recording::ColumnType> types;
  std::string (*group_of)(const std::string& column) = nullptr;
};

/// @nonrt The recordings rig.recordings asks of a side beyond its CSV (<stream>.mcap,
/// <stream>.h5), each opened with the resolved configuration, and with `memory` the record in
/// memory (*memory: it, owned by the sinks); an error names the file.
Expected<std::vector<std::unique_ptr<recording::RecordSink>>> open_recordings(
    const ProcessContext& ctx, const std::string& stream, const std::string& header,
    const std::vector<recording::ColumnType>& types,
    std::string (*group_of)(const std::string& column), recording::MemoryRecord** memory = nullptr);

/// @nonrt A sweep's worker: the loop begins (nothing otherwise).
void tell_worker_started(const ProcessContext& ctx);
/// @nonrt A sweep's worker: the run's record in memory to the sweep (nothing otherwise).
void send_to_worker(const ProcessContext& ctx, const std::string& stream,
                    const recording::MemoryRecord* memory);

/// @nonrt The run's summary (<stream>_summary.json) as an attachment.
std::vector<recording::Attachment> summary_attachments(const ProcessContext& ctx,
                                                       const std::string& stream);

/// @nonrt After the summary: the recordings get it and close; a failure is logged.
void close_recordings(const ProcessContext& ctx, const std::string& stream,
                      std::vector<Error> errors);

/// @nonrt Logs an error and returns exit code 2.
int fail_startup(const ProcessContext& ctx, const Error& e);

/// @nonrt Writes <role>_summary.json: the head, the loop's sections and its wall time, then the
/// sections every process writes. Returns rc, or 2 if the file cannot be written.
int write_summary(const ProcessContext& ctx, const char* role, int rc, SideLoop& loop,
                  double loop_wall_s, const RtReport& rt, const daq::WireCounters& wire,
                  const std::vector<daq::ChannelSettings>& inputs, const TelemetryCounts& telemetry,
                  const daq::DdsBridge* bridge = nullptr);

/// @nonrt The common sequence around one side's loop. make_loop(io, recorder) builds the loop
/// once the I/O and the recorder are open (and before real time is entered).
template <typename Record>
int run_side(
    ProcessContext& ctx, shm::Side side, int core, const TelemetrySpec<Record>& t,
    const std::function<std::unique_ptr<SideLoop>(SideIo&, Recorder<Record>&)>& make_loop) {
  const bool plant = side == shm::Side::kPlant;
  auto io = open_side_io(ctx.cfg, side, ctx.out_dir);
  if (io && io->bridge) {
    ctx.log->info("wire over DDS: {}", io->bridge->describe());
    if (!io->bridge->realtime()) {
      ctx.log->warn(
          "wire over DDS: SCHED_FIFO refused for the bridge's and the engine's threads: a load on "
          "this machine can delay every sample by a scheduler time slice");
    }
  }
  if (!io) return fail_startup(ctx, io.error());
  // The live scope's tap, in real time (lock-step formats its telemetry after the loop). A tap
  // left by a killed process of this instance goes first, and again at the end.
  const auto remove_stale = [&] {
    if (const int n = remove_stale_taps(ctx.cfg.rig.shm_prefix, ctx.cfg.rig.instance); n > 0) {
      ctx.log->info("removed {} scope tap(s) of a process that was killed", n);
    }
  };
  remove_stale();
  typename Recorder<Record>::Tap tap;
  if (ctx.cfg.mode == RunMode::kRealtime && ctx.cfg.rig.scope_decimation > 0) {
    auto s = ScopeTap::create(scope_segment_name(ctx.cfg.rig.shm_prefix, ctx.cfg.rig.instance,
                                                 plant ? "plant" : "controller"),
                              t.header);
    if (!s) return fail_startup(ctx, s.error());
    tap = {std::move(*s), t.values, static_cast<std::uint64_t>(ctx.cfg.rig.scope_decimation)};
  }
  const char* stream = plant ? "plant" : "controller";
  typename Recorder<Record>::Recordings recordings;
  recording::MemoryRecord* memory = nullptr;  // a sweep's worker's record
  if (t.words != nullptr) {
    auto sinks = open_recordings(ctx, stream, t.header, t.types, t.group_of,
                                 ctx.worker != nullptr ? &memory : nullptr);
    if (!sinks) return fail_startup(ctx, sinks.error());
    recordings = {std::move(*sinks), t.words};
  }
  const std::string csv =
      ctx.cfg.rig.records("csv") ? ctx.out_dir + "/" + t.csv_name : std::string();
  auto rec = Recorder<Record>::open(csv, t.header, t.format, ctx.log, std::move(tap),
                                    std::move(recordings));
  if (!rec) return fail_startup(ctx, rec.error());
  if (ctx.cfg.mode == RunMode::kLockstep) {
    // Lock-step formats its telemetry after the loop (both periods are equal there).
    const auto records = static_cast<std::size_t>(
        std::llround(ctx.cfg.duration_s / ctx.cfg.period_s) / ctx.cfg.rig.telemetry_decimation + 2);
    if (memory != nullptr) memory->reserve(records);
    if (!(*rec)->reserve_batch(records)) {
      ctx.log->info("telemetry of {} records formatted during the run (over the batch budget)",
                    records);
    }
  }
  auto loop = make_loop(*io, **rec);
  // The console: live changes from the scope, in real time (a lock-step run repeats them from
  // its [[schedule]]). Without it the rig runs on; the scope then only watches.
  std::unique_ptr<Console> console;
  if (ctx.cfg.mode == RunMode::kRealtime) {
    auto c = Console::start(ctx.cfg, plant ? "plant" : "controller", loop->inbox(), ctx.log);
    if (c) {
      console = std::move(*c);
    } else {
      ctx.log->warn("no console for live changes: {}", c.error().message);
    }
  }
  auto rt = enter_realtime(ctx, core);
  if (!rt) return fail_startup(ctx, rt.error());
  tell_worker_started(ctx);
  const std::int64_t started_ns = monotonic_ns();
  const int rc = loop->run();
  const double loop_wall_s = static_cast<double>(monotonic_ns() - started_ns) * 1e-9;
  console.reset();
  (*rec)->stop();
  remove_stale();
  if (const std::string why = loop->ending(); rc != 0 && !why.empty()) ctx.log->error("{}", why);
  const int code = write_summary(
      ctx, stream, rc, *loop, loop_wall_s, rt->report(), io->io->counters(),
      plant ? ctx.cfg.wire.command : ctx.cfg.wire.sensors,
      {(*rec)->written_records(), (*rec)->lost_records(), (*rec)->lost_events()}, io->bridge.get());
  send_to_worker(ctx, stream, memory);
  close_recordings(ctx, stream, (*rec)->close_recordings(summary_attachments(ctx, stream)));
  return code;
}

}  // namespace hil::rig
