// daq_selftest: drives each analog output through a sweep and checks the matching input -
// gain, offset, noise in LSB, delay - the loopback test of a rig's DAQ path. On the virtual
// wire both sides are opened in this process (plant outputs -> controller inputs and back); on
// comedi (wire.kind = "comedi") the card of --side is tested with a loopback cable from each
// output k to input k. Exit 0 when every channel is within tolerance, 1 when one is not, 2 on
// bad input.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "daq/comedi_backend.hpp"
#include "daq/virtual_wire.hpp"
#include "experiment/config.hpp"
#include "rig/json.hpp"
#include "rig/process.hpp"

namespace {

using hil::daq::AnalogIo;
using hil::daq::ChannelSettings;

struct Result {
  std::string name;
  double gain = 0, offset_lsb = 0, noise_lsb = 0, delay_us = 0;
  bool ok = false;
};

// Writes `level` on output `out` (the others mid-span) and returns `repeats` reads of input
// `in`, each at its own instant `now` (the virtual wire's ADC draws fresh noise per read).
std::vector<double> readings(AnalogIo& writer, AnalogIo& reader, std::size_t out, std::size_t in,
                             const std::vector<ChannelSettings>& outs, double level, int repeats,
                             std::int64_t& now, bool& beat) {
  std::array<double, hil::daq::kMaxChannels> v{};
  for (std::size_t i = 0; i < outs.size(); ++i) v[i] = 0.5 * (outs[i].eng_min + outs[i].eng_max);
  v[out] = level;
  beat = !beat;
  (void)writer.write_outputs(v, beat, now);
  std::vector<double> r;
  for (int k = 0; k < repeats; ++k) {
    now += 1'000'000;  // one period later
    hil::daq::InputFrame f;
    if (reader.read_inputs(f, 0.0, now) == hil::daq::IoStatus::kOk) r.push_back(f.value[in]);
  }
  return r;
}

Result test_channel(AnalogIo& writer, AnalogIo& reader, std::size_t out, std::size_t in,
                    const std::vector<ChannelSettings>& outs, const ChannelSettings& ch_in,
                    int levels, int repeats, std::int64_t& now, bool& beat) {
  Result res;
  res.name = outs[out].name;
  const double lo = outs[out].eng_min, hi = outs[out].eng_max;
  const double lsb = (ch_in.eng_max - ch_in.eng_min) / 65535.0;
  double sx = 0, sy = 0, sxx = 0, sxy = 0, var = 0;
  long n = 0, nv = 0;
  for (int l = 0; l < levels; ++l) {
    const double x = lo + (hi - lo) * (0.1 + 0.8 * l / std::max(1, levels - 1));
    auto r = readings(writer, reader, out, in, outs, x, repeats, now, beat);
    if (r.empty()) continue;
    double mean = 0;
    for (double y : r) mean += y;
    mean /= static_cast<double>(r.size());
    for (double y : r) {
      sx += x, sy += y, sxx += x * x, sxy += x * y;
      ++n;
      var += (y - mean) * (y - mean);
      ++nv;
    }
  }
  if (n < 2) return res;
  const double d = n * sxx - sx * sx;
  res.gain = (n * sxy - sx * sy) / d;
  res.offset_lsb = ((sy - res.gain * sx) / n) / lsb;
  res.noise_lsb = std::sqrt(var / std::max(1L, nv - 1)) / lsb;
  // Delay: a step from the low to the high end of the sweep; the first read past halfway.
  auto before = readings(writer, reader, out, in, outs, lo + 0.1 * (hi - lo), 3, now, beat);
  std::array<double, hil::daq::kMaxChannels> v{};
  for (std::size_t i = 0; i < outs.size(); ++i) v[i] = 0.5 * (outs[i].eng_min + outs[i].eng_max);
  v[out] = lo + 0.9 * (hi - lo);
  const std::int64_t step_at = now;
  (void)writer.write_outputs(v, !beat, step_at);
  res.delay_us = -1;
  for (std::int64_t t = 0; t <= 10'000'000; t += 10'000) {  // 10 us steps, up to 10 ms
    hil::daq::InputFrame f;
    if (reader.read_inputs(f, 0.0, step_at + t) == hil::daq::IoStatus::kOk &&
        f.value[in] > lo + 0.5 * (hi - lo)) {
      res.delay_us = static_cast<double>(t) / 1e3;
      break;
    }
  }
  now = step_at + 20'000'000;
  res.ok = std::abs(res.gain - 1.0) < 0.005 && std::abs(res.offset_lsb) < 3.0 &&
           res.noise_lsb < 1.5 * ch_in.noise_lsb + 0.5 && res.delay_us >= 0;
  return res;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config, out_json, side = "plant";
  std::vector<std::string> sets;
  int levels = 11, repeats = 200;
  CLI::App app{"DAQ loopback self-test: gain, offset, noise (LSB) and delay of every channel",
               "daq_selftest"};
  app.add_option("--config", config, "Experiment file (TOML): the wire and its channels")
      ->required();
  app.add_option("--set", sets, "Override a key: section.key=value (repeatable)");
  app.add_option("--side", side, "comedi: whose card (plant or controller)")
      ->check(CLI::IsMember({"plant", "controller"}));
  app.add_option("--levels", levels, "Sweep levels per channel")->check(CLI::Range(2, 1000));
  app.add_option("--repeats", repeats, "Reads per level")->check(CLI::Range(2, 100000));
  app.add_option("--json", out_json, "Write the results here too");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  sets.push_back("rig.instance=\"selftest-" + std::to_string(getpid()) + "\"");
  auto cfg = hil::rig::load_experiment(config, sets);
  if (!cfg) {
    std::fprintf(stderr, "daq_selftest: %s\n", cfg.error().message.c_str());
    return 2;
  }
  const auto& w = cfg->wire;
  std::vector<Result> results;
  std::int64_t now = 1'000'000'000;
  bool beat = false;
  if (w.kind == hil::rig::WireKind::kVirtual) {
    auto plant = hil::rig::open_side_io(*cfg, hil::shm::Side::kPlant);
    if (!plant) {
      std::fprintf(stderr, "daq_selftest: %s\n", plant.error().message.c_str());
      return 2;
    }
    hil::daq::WireOptions options;
    options.input_delay_ns = static_cast<std::int64_t>(w.sensor_delay_us * 1e3);
    auto ctl =
        hil::daq::VirtualWire::open(hil::rig::wire_segment_name(*cfg), hil::shm::Side::kController,
                                    w.sensors, w.command, cfg->seed, options);
    if (!ctl) {
      std::fprintf(stderr, "daq_selftest: %s\n", ctl.error().message.c_str());
      return 2;
    }
    for (std::size_t i = 0; i < w.sensors.size(); ++i) {
      results.push_back(test_channel(*plant->io, **ctl, i, i, w.sensors, w.sensors[i], levels,
                                     repeats, now, beat));
    }
    for (std::size_t i = 0; i < w.command.size(); ++i) {
      results.push_back(test_channel(**ctl, *plant->io, i, i, w.command, w.command[i], levels,
                                     repeats, now, beat));
    }
  } else {
    const bool plant = side == "plant";
    const auto& ins = plant ? w.command : w.sensors;
    const auto& outs = plant ? w.sensors : w.command;
    auto io = hil::daq::open_comedi(plant ? w.device : w.controller_device, ins, outs,
                                    w.heartbeat_out, w.heartbeat_in);
    if (!io) {
      std::fprintf(stderr, "daq_selftest: %s\n", io.error().message.c_str());
      return 2;
    }
    for (std::size_t i = 0; i < std::min(ins.size(), outs.size()); ++i) {
      results.push_back(test_channel(**io, **io, i, i, outs, ins[i], levels, repeats, now, beat));
    }
  }
  std::printf("%-16s %9s %12s %11s %10s  %s\n", "channel", "gain", "offset[LSB]", "noise[LSB]",
              "delay[us]", "");
  bool all = true;
  hil::rig::Json j;
  j.begin_object().value("wire", w.kind == hil::rig::WireKind::kVirtual ? "virtual" : "comedi");
  j.begin_array("channels");
  for (const auto& r : results) {
    std::printf("%-16s %9.5f %12.2f %11.2f %10.0f  %s\n", r.name.c_str(), r.gain, r.offset_lsb,
                r.noise_lsb, r.delay_us, r.ok ? "ok" : "FAIL");
    all = all && r.ok;
    j.begin_object()
        .value("name", r.name)
        .value("gain", r.gain)
        .value("offset_lsb", r.offset_lsb)
        .value("noise_lsb", r.noise_lsb)
        .value("delay_us", r.delay_us)
        .value("ok", r.ok)
        .end_object();
  }
  j.end_array().value("ok", all).end_object();
  if (!out_json.empty()) {
    if (auto ok = hil::rig::write_file(out_json, j.str() + "\n"); !ok) {
      std::fprintf(stderr, "daq_selftest: %s\n", ok.error().message.c_str());
      return 2;
    }
  }
  std::printf(
      "tolerance: |gain - 1| < 0.5 %%, |offset| < 3 LSB, noise < 1.5 x configured + 0.5 LSB\n");
  return all ? 0 : 1;
}
