#include "rig/process.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "daq/comedi_backend.hpp"

namespace hil::rig {
namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop.store(true, std::memory_order_relaxed); }

// <out>/<role>.log in the rig's pattern (truncated, or appended to), flushed at every warning,
// and the console for warnings and errors when with_console; nullptr if it cannot be opened.
std::shared_ptr<spdlog::logger> open_log(const std::string& out, const std::string& role,
                                         bool truncate, bool with_console) {
  try {
    auto file =
        std::make_shared<spdlog::sinks::basic_file_sink_mt>(out + "/" + role + ".log", truncate);
    std::vector<spdlog::sink_ptr> sinks{file};
    if (with_console) {
      auto console = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
      console->set_level(spdlog::level::warn);
      sinks.push_back(console);
    }
    auto log = std::make_shared<spdlog::logger>(role, sinks.begin(), sinks.end());
    log->set_pattern("%Y-%m-%dT%H:%M:%S.%f [%n] %l: %v");
    log->flush_on(spdlog::level::warn);
    return log;
  } catch (const spdlog::spdlog_ex&) {
    return nullptr;
  }
}

}  // namespace

int parse_command_line(int argc, char** argv, const char* role, const char* description,
                       ProcessOptions& o) {
  CLI::App app{description, role};
  app.add_option("--config", o.config,
                 "Experiment file (TOML), e.g. config/experiments/adaptive.toml");
  app.add_flag("--worker", o.worker,
               "Run the cases given on stdin one after another (a sweep's worker; "
               "rig/worker.hpp), each with its own config, run folder and --set");
  app.add_option("--set", o.sets,
                 "Override a key after the file: section.key=value (TOML value; repeatable), "
                 "e.g. --set controller.pid.kp=800");
  app.add_option("--out", o.out, "Run folder for telemetry, log, summary and resolved config")
      ->capture_default_str();
  app.add_flag("--strict-rt", o.strict_rt,
               "Fail instead of warning when SCHED_FIFO, affinity, mlockall or cpu_dma_latency "
               "cannot be obtained");
  app.add_flag("--lockstep", o.lockstep,
               "Alternate with the peer sample by sample (deterministic, faster than real time)");
  app.add_option("--duration", o.duration_s,
                 "Run length in seconds (overrides experiment.duration_s)");
  try {
    app.parse(argc, argv);
    if (o.config.empty() && !o.worker) throw CLI::RequiredError("--config");
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return -1;
}

Expected<void> write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  if (!f) return fail("cannot write " + path + ": " + std::strerror(errno));
  f << text;
  f.close();
  if (!f) return fail("cannot write " + path + ": " + std::strerror(errno));
  return {};
}

Expected<ProcessContext> start_process(const ProcessOptions& o, const std::string& role,
                                       Resolve resolve) {
  std::vector<std::string> sets = o.sets;
  if (o.lockstep) sets.push_back("experiment.mode=\"lockstep\"");
  if (o.strict_rt) sets.push_back("rig.strict_rt=true");
  if (o.duration_s >= 0.0) sets.push_back("experiment.duration_s=" + std::to_string(o.duration_s));
  auto cfg = load_experiment(o.config, sets, resolve);
  if (!cfg) return cfg.error();
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) return fail("run folder " + o.out + " cannot be created: " + ec.message());
  const std::string probe = o.out + "/." + role + ".probe";
  if (auto ok = write_file(probe, "ok\n"); !ok) {
    return fail("run folder " + o.out + " is not writable: " + ok.error().message);
  }
  std::filesystem::remove(probe, ec);
  if (auto ok = write_file(o.out + "/config." + role + ".toml", cfg->resolved_toml); !ok) {
    return ok.error();
  }
  auto log = open_log(o.out, role, true, true);
  if (!log) return fail("cannot open the log in " + o.out);
  return ProcessContext{std::move(*cfg), o.out, log};
}

void record_refusal(const ProcessOptions& o, const std::string& role, const std::string& reason) {
  if (o.out.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  // The process's own log, without its console (which has the reason already), so that the
  // launcher and summarize.py read it as any error line.
  if (auto log = open_log(o.out, role, false, false)) log->error("{}", reason);
}

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() noexcept { return g_stop.load(std::memory_order_relaxed); }

std::string wire_segment_name(const ExperimentSettings& cfg) {
  return shm::segment_name(cfg.rig.shm_prefix, cfg.rig.instance, "wire");
}

Expected<SideIo> open_side_io(const ExperimentSettings& cfg, shm::Side side,
                              const std::string& out_dir) {
  const bool plant = side == shm::Side::kPlant;
  const auto& inputs = plant ? cfg.wire.command : cfg.wire.sensors;
  const auto& outputs = plant ? cfg.wire.sensors : cfg.wire.command;
  SideIo out;
  if (cfg.wire.kind == WireKind::kDds) {
    // This process's own wire; the bridge plays the other side of it over the network.
    const char* role = plant ? "plant" : "controller";
    const std::string name =
        shm::segment_name(cfg.rig.shm_prefix, cfg.rig.instance, std::string("dds-") + role);
    const SampleClocks clocks = SampleClocks::of(cfg);
    const std::int64_t watchdog_ns = clocks.watchdog_ns;
    const std::string csv = out_dir.empty() ? "" : out_dir + "/network_" + role + ".csv";
    const std::int64_t period_ns = plant ? clocks.plant_period_ns : clocks.period_ns;
    // What this side receives is played out the configured delay after its source instant.
    const auto playout_ns = static_cast<std::int64_t>(
        (plant ? cfg.wire.command_delay_us : cfg.wire.sensor_delay_us) * 1e3);
    // With playout the wire holds each sample until its source instant plus the delay, and the
    // heartbeat line, which travels in the sample, with it. Without, the network is the delay
    // (wire.*_delay_us then say how long it is expected to be, for the compensation). The
    // bridge's sender waits for each frame.
    daq::WireOptions options;
    options.input_delay_ns = cfg.wire.dds.playout ? playout_ns : 0;
    options.heartbeat_delayed = cfg.wire.dds.playout;
    options.analog = cfg.wire.dds.quantize;
    options.wake_peer = true;
    std::unique_ptr<daq::VirtualWire> wire;
    if (plant) {
      auto w = daq::VirtualWire::create(name, side, inputs, outputs, cfg.seed, options);
      if (!w) return w.error();
      wire = std::move(*w);
    }
    // The bridge's threads run just below the loops' priority.
    auto bridge = daq::DdsBridge::start(cfg.wire.dds, cfg.rig.instance, name, side, inputs, outputs,
                                        period_ns, watchdog_ns, playout_ns,
                                        std::max(1, cfg.rig.priority - 10), csv);
    if (!bridge) return bridge.error();
    if (!plant) {
      auto w = daq::VirtualWire::open(name, side, inputs, outputs, cfg.seed, options);
      if (!w) return w.error();
      wire = std::move(*w);
    }
    out.bridge = std::move(*bridge);
    out.io = std::move(wire);
    return out;
  }
  if (cfg.wire.kind == WireKind::kComedi) {
    auto io = daq::open_comedi(plant ? cfg.wire.device : cfg.wire.controller_device, inputs,
                               outputs, cfg.wire.heartbeat_out, cfg.wire.heartbeat_in);
    if (!io) return io.error();
    out.io = std::move(*io);
    return out;
  }
  const std::string name = wire_segment_name(cfg);
  daq::WireOptions options;
  options.input_delay_ns = static_cast<std::int64_t>(
      (plant ? cfg.wire.command_delay_us : cfg.wire.sensor_delay_us) * 1e3);
  options.lockstep = cfg.mode == RunMode::kLockstep;
  if (plant) {
    auto w = daq::VirtualWire::create(name, side, inputs, outputs, cfg.seed, options);
    if (!w) return w.error();
    out.io = std::move(*w);
    return out;
  }
  const std::int64_t began_ns = monotonic_ns();
  const std::int64_t give_up = began_ns + SampleClocks::of(cfg).attach_timeout_ns;
  for (;;) {
    auto w = daq::VirtualWire::open(name, side, inputs, outputs, cfg.seed, options);
    if (w && cfg.mode == RunMode::kLockstep) {
      out.io = std::move(*w);
      return out;
    }
    if (w) {  // real time: follow a restarted plant, as a card stays plugged in
      out.io =
          std::make_unique<daq::ReattachingWire>(std::move(*w), name, inputs, outputs, cfg.seed);
      return out;
    }
    const bool transient = w.error().transient;  // no segment yet, or one being set up
    if (!transient) return fail(w.error().message);
    // Say what ended the wait: our own time-out, or a stop (the launcher stops the controller
    // when the plant was refused), with the time actually waited.
    const std::int64_t now = monotonic_ns();
    char waited_text[32];
    std::snprintf(waited_text, sizeof waited_text, "%.3f s",
                  static_cast<double>(now - began_ns) * 1e-9);
    const std::string waited = waited_text;
    if (stop_requested()) {
      return fail(w.error().message + " (stopped after waiting " + waited +
                  " for the plant: the plant never opened the wire)");
    }
    if (now > give_up) {
      return fail(w.error().message + " (waited " + waited +
                  " for the plant, rig.attach_timeout_s)");
    }
    // A millisecond: a sweep's worker starts each case's controller with its plant, and the
    // plant's segment is there a millisecond or two later (a failed open costs microseconds).
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

Expected<RtEnvironment> enter_realtime(const ProcessContext& ctx, int core) {
  const auto& cfg = ctx.cfg;
  auto rt = RtEnvironment::apply(
      {core, cfg.rig.priority, cfg.rig.strict_rt, cfg.mode == RunMode::kRealtime});
  if (rt) {
    const RtReport& r = rt->report();
    ctx.log->info(
        "real-time: kernel {} ({}), SCHED_FIFO {} priority {}, core {}, mlockall {}, "
        "cpu_dma_latency {}",
        r.kernel, r.preemption, r.sched_fifo, r.priority,
        r.pinned ? std::to_string(r.core) : std::string("not pinned"), r.memory_locked,
        r.dma_latency_held);
    for (const auto& w : r.warnings) ctx.log->warn("real-time: {}", w);
  }
  return rt;
}

void json_head(Json& j, const char* role, const ExperimentSettings& cfg, int exit_code) {
  j.value("role", role)
      .value("experiment", cfg.name)
      .value("mode", mode_name(cfg.mode))
      .value("seed", static_cast<unsigned long long>(cfg.seed))
      .value("exit_code", exit_code);
}

void json_process_sections(Json& j, const TimingStats& timing, const RtReport& rt,
                           const daq::WireCounters& wire,
                           const std::vector<daq::ChannelSettings>& inputs,
                           unsigned long long safe_events, const TelemetryCounts& telemetry) {
  json_timing(j, "timing", timing);
  json_rt(j, "realtime", rt);
  json_wire(j, "wire", wire, inputs);
  j.value("safe_state_events", safe_events);
  j.begin_object("telemetry")
      .value("records", telemetry.records)
      .value("lost", telemetry.lost)
      .value("lost_events", telemetry.lost_events)
      .end_object();
}

void json_timing(Json& j, const char* key, const TimingStats& t) {
  j.begin_object(key);
  j.begin_object("wakeup_latency_us")
      .value("p50", t.latency_percentile_us(0.5))
      .value("p99", t.latency_percentile_us(0.99))
      .value("p999", t.latency_percentile_us(0.999))
      .value("max", t.latency_max_us())
      .end_object();
  j.value("exec_mean_us", t.exec_mean_us()).value("exec_max_us", t.exec_max_us());
  j.value("overruns", static_cast<unsigned long long>(t.overruns()))
      .value("skipped", static_cast<unsigned long long>(t.skipped()))
      .value("cycles", static_cast<unsigned long long>(t.cycles()))
      .value("stalls", static_cast<unsigned long long>(t.stalls()))
      .value("late_over_100us", static_cast<unsigned long long>(t.late_over_100us()))
      .value("late_over_1ms", static_cast<unsigned long long>(t.late_over_1ms()));
  j.begin_array("histogram_us");  // [bin_us, count] for non-empty bins
  const auto& h = t.histogram();
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (h[i] == 0) continue;
    j.begin_array()
        .value(nullptr, static_cast<unsigned long long>(i))
        .value(nullptr, static_cast<unsigned long long>(h[i]))
        .end_array();
  }
  j.end_array();
  j.end_object();
}

void json_rt(Json& j, const char* key, const RtReport& r) {
  j.begin_object(key)
      .value("kernel", r.kernel)
      .value("preemption", r.preemption)
      .value("sched_fifo", r.sched_fifo)
      .value("priority", r.priority)
      .value("pinned", r.pinned)
      .value("core", r.core)
      .value("memory_locked", r.memory_locked)
      .value("cpu_dma_latency_held", r.dma_latency_held);
  j.begin_array("warnings");
  for (const auto& w : r.warnings) j.value(nullptr, w);
  j.end_array().end_object();
}

void json_wire(Json& j, const char* key, const daq::WireCounters& c,
               const std::vector<daq::ChannelSettings>& inputs) {
  j.begin_object(key)
      .value("frames_written", static_cast<unsigned long long>(c.frames_written))
      .value("reads", static_cast<unsigned long long>(c.reads))
      .value("stale_reads", static_cast<unsigned long long>(c.stale_reads))
      .value("lost_frames", static_cast<unsigned long long>(c.lost_frames))
      .value("errors", static_cast<unsigned long long>(c.errors));
  j.begin_object("channels");
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    j.begin_object(inputs[i].name.c_str())
        .value("saturated", static_cast<unsigned long long>(c.saturated[i]))
        .value("dropped", static_cast<unsigned long long>(c.dropped[i]))
        .value("spikes", static_cast<unsigned long long>(c.spikes[i]))
        .value("frozen", static_cast<unsigned long long>(c.frozen[i]))
        .value("nan", static_cast<unsigned long long>(c.nans[i]))
        .value("offset_or_drift", static_cast<unsigned long long>(c.offset[i]))
        .end_object();
  }
  j.end_object().end_object();
}

}  // namespace hil::rig
