#include "rig/process_skeleton.hpp"

#include <exception>
#include <fstream>
#include <sstream>

#include "multi_axis/multi_axis_plant.hpp"
#include "recording/hdf5_writer.hpp"
#include "recording/mcap_writer.hpp"
#include "recording/memory_record.hpp"
#include "rig/worker.hpp"

namespace hil::rig {

int process_main(int argc, char** argv, const ProcessRole& role) {
  try {
    ProcessOptions opts;
    const int rc = parse_command_line(argc, argv, role.exe, role.description, opts);
    if (rc >= 0) return rc;
    if (opts.worker) return run_worker(opts, role.exe, role.role, role.resolve, role.run);
    auto ctx = start_process(opts, role.role, role.resolve);
    if (!ctx) {
      std::fprintf(stderr, "%s: %s\n", role.exe, ctx.error().message.c_str());
      record_refusal(opts, role.role, ctx.error().message);
      return 2;
    }
    install_stop_handlers();
    return role.run(*ctx);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: fatal: %s\n", role.exe, e.what());
    return 1;
  }
}

int fail_startup(const ProcessContext& ctx, const Error& e) {
  ctx.log->error("{}", e.message);
  return 2;
}

int write_summary(const ProcessContext& ctx, const char* role, int rc, SideLoop& loop,
                  double loop_wall_s, const RtReport& rt, const daq::WireCounters& wire,
                  const std::vector<daq::ChannelSettings>& inputs, const TelemetryCounts& telemetry,
                  const daq::DdsBridge* bridge) {
  Json j;
  j.begin_object();
  json_head(j, role, ctx.cfg, rc);
  loop.summarize(j);
  loop.inbox().summarize(j);
  j.value("loop_wall_s", loop_wall_s);
  json_process_sections(j, loop.stats(), rt, wire, inputs, loop.safe_events(), telemetry);
  if (bridge != nullptr) {
    const daq::DdsCounters c = bridge->counters();
    j.begin_object("dds")
        .value("topics", bridge->describe())
        .value("realtime_threads", bridge->realtime())
        .value("sent", static_cast<unsigned long long>(c.sent))
        .value("received", static_cast<unsigned long long>(c.received))
        .value("rejected", static_cast<unsigned long long>(c.rejected))
        .value("late", static_cast<unsigned long long>(c.late))
        .value("reordered", static_cast<unsigned long long>(c.reordered))
        .value("deadline_missed", static_cast<unsigned long long>(c.deadline_missed))
        .value("liveliness_lost", static_cast<unsigned long long>(c.liveliness_lost))
        .value("inconsistent_topic", static_cast<unsigned long long>(c.inconsistent_topic))
        .value("table_mismatch", static_cast<unsigned long long>(c.table_mismatch));
    if (const std::string why = bridge->refusal(); !why.empty()) {
      ctx.log->error("{}", why);
      j.value("refusal", why);
    }
    j.begin_object("network_latency_us")
        .value("p50", c.latency_p50_us)
        .value("p99", c.latency_p99_us)
        .value("max", c.latency_max_us)
        .value("samples", static_cast<unsigned long long>(c.latency_samples))
        .end_object()
        .end_object();
  }
  j.end_object();
  const std::string path = ctx.out_dir + "/" + role + "_summary.json";
  if (auto ok = write_file(path, j.str() + "\n"); !ok) return fail_startup(ctx, ok.error());
  return rc;
}

Expected<std::vector<std::unique_ptr<recording::RecordSink>>> open_recordings(
    const ProcessContext& ctx, const std::string& stream, const std::string& header,
    const std::vector<recording::ColumnType>& types,
    std::string (*group_of)(const std::string& column), recording::MemoryRecord** memory) {
  std::vector<std::unique_ptr<recording::RecordSink>> sinks;
  const auto& rig = ctx.cfg.rig;
  if (!rig.records("mcap") && !rig.records("hdf5") && memory == nullptr) return sinks;
  // A table signal's column carries the table's unit; the others' follow from their names.
  const auto unit_of = [&ctx, &stream](const std::string& column) -> std::string {
    for (const auto* table : {&ctx.cfg.wire.sensors, &ctx.cfg.wire.command}) {
      for (const auto& ch : *table) {
        if (column == "sensor_" + ch.name || column == "command_" + ch.name) return ch.unit;
      }
    }
    // A multi-axis plant's outputs are plant.csv's columns by their own names.
    if (stream == "plant" && ctx.cfg.plant.model == plant::PlantModelKind::kMultiAxis) {
      return multi_axis::output_unit(column);
    }
    return "";
  };
  auto layout = recording::make_layout(stream, header, types, unit_of, group_of);
  if (!layout) return layout.error();
  const std::vector<recording::Attachment> config = {
      {"config", "config." + stream + ".toml", "application/toml", ctx.cfg.resolved_toml}};
  if (memory != nullptr) {
    auto m = std::make_unique<recording::MemoryRecord>(*layout);
    *memory = m.get();
    sinks.push_back(std::move(m));
  }
  if (rig.records("mcap")) {
    recording::McapOptions options;
    options.compression = rig.mcap_compression == "none" ? recording::Compression::kNone
                                                         : recording::Compression::kZstd;
    auto w =
        recording::McapWriter::open(ctx.out_dir + "/" + stream + ".mcap", *layout, options, config);
    if (!w) return w.error();
    sinks.push_back(std::move(*w));
  }
  if (rig.records("hdf5")) {
    auto w = recording::Hdf5Writer::open(ctx.out_dir + "/" + stream + ".h5", *layout, config);
    if (!w) return w.error();
    sinks.push_back(std::move(*w));
  }
  return sinks;
}

std::vector<recording::Attachment> summary_attachments(const ProcessContext& ctx,
                                                       const std::string& stream) {
  const std::string name = stream + "_summary.json";
  std::ifstream in(ctx.out_dir + "/" + name);
  if (!in.is_open()) return {};
  std::stringstream text;
  text << in.rdbuf();
  return {{"summary", name, "application/json", text.str()}};
}

void tell_worker_started(const ProcessContext& ctx) {
  if (ctx.worker != nullptr) ctx.worker->started();
}

void send_to_worker(const ProcessContext& ctx, const std::string& stream,
                    const recording::MemoryRecord* memory) {
  if (ctx.worker != nullptr && memory != nullptr) ctx.worker->send_records(stream, *memory);
}

void close_recordings(const ProcessContext& ctx, const std::string& stream,
                      std::vector<Error> errors) {
  for (const auto& e : errors) ctx.log->error("recording of {}: {}", stream, e.message);
}

}  // namespace hil::rig
