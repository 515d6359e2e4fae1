// [wire]: the backend and the analog channels (experiment/config_sections.hpp).
#include "experiment/config_sections.hpp"

namespace hil::rig {
namespace {

void read_faults(Section f, daq::ChannelFaults& x) {
  f.get("drop_probability", x.drop_probability);
  f.get("spike_probability", x.spike_probability);
  f.get("spike_lsb", x.spike_lsb);
  f.get("offset", x.offset);
  f.get("drift_per_s", x.drift_per_s);
  f.get("freeze_from_s", x.freeze_from_s);
  f.get("nan_from_s", x.nan_from_s);
  f.get("saturate_from_s", x.saturate_from_s);
  f.get("until_s", x.until_s);
  f.finish();
}

void read_channel(Section s, daq::ChannelSettings& c) {
  s.get("eng_min", c.eng_min);
  s.get("eng_max", c.eng_max);
  s.get_choice("range", c.range,
               {{"pm10v", daq::SignalRange::kBipolar10V},
                {"0-10v", daq::SignalRange::kUnipolar10V},
                {"4-20ma", daq::SignalRange::kCurrent4to20mA}});
  s.get("noise_lsb", c.noise_lsb);
  s.get("delay_samples", c.delay_samples);
  s.get("subdevice", c.subdevice);
  s.get("channel", c.channel);
  s.get("range_index", c.range_index);
  s.get("aref", c.aref);
  if (s.has("faults")) read_faults(s.sub("faults"), c.faults);
  s.finish();
}

}  // namespace

std::string signal_names(const std::vector<daq::ChannelSettings>& channels) {
  std::string list;
  for (const auto& c : channels) list += (list.empty() ? "" : ", ") + c.name;
  return list.empty() ? "none" : list;
}

void read_wire(Section w, WireSettings& wire) {
  w.get_choice(
      "kind", wire.kind,
      {{"virtual", WireKind::kVirtual}, {"comedi", WireKind::kComedi}, {"dds", WireKind::kDds}});
  w.get("device", wire.device);
  w.get("controller_device", wire.controller_device);
  // The wire-wide noise is every channel's default; a channel's own noise_lsb wins.
  w.get("noise_lsb", wire.noise_lsb);
  w.get("clock_error_ppm", wire.clock_error_ppm);
  w.get_choice("sync", wire.sync, {{"free", SyncMode::kFree}, {"triggered", SyncMode::kTriggered}});
  w.get("trigger_delay_us", wire.trigger_delay_us);
  w.get("sensor_delay_us", wire.sensor_delay_us);
  w.get("command_delay_us", wire.command_delay_us);
  {
    Section h = w.sub("heartbeat");
    h.get("out_subdevice", wire.heartbeat_out.subdevice);
    h.get("out_channel", wire.heartbeat_out.channel);
    h.get("in_subdevice", wire.heartbeat_in.subdevice);
    h.get("in_channel", wire.heartbeat_in.channel);
    h.finish();
  }
  {
    Section d = w.sub("dds");
    d.get("domain_id", wire.dds.domain_id);
    d.get("interface", wire.dds.interface);
    d.get_strings("peers", wire.dds.peers);
    d.get("topic_prefix", wire.dds.topic_prefix);
    d.get("quantize", wire.dds.quantize);
    d.get("playout", wire.dds.playout);
    d.get_choice("clocks", wire.dds.synchronized_clocks,
                 {{"synchronized", true}, {"independent", false}});
    d.finish();
  }
  for (auto& c : wire.sensors) c.noise_lsb = wire.noise_lsb;
  for (auto& c : wire.command) c.noise_lsb = wire.noise_lsb;
  // Each signal's converter; a section of no signal of the table names the table's signals.
  for (auto* list : {&wire.sensors, &wire.command}) {
    const bool sensors = list == &wire.sensors;
    Section dir = w.sub(sensors ? "sensors" : "command");
    for (auto& c : *list) read_channel(dir.sub(c.name), c);
    if (const auto left = dir.unread(); !left.empty()) {
      dir.error(left.front(), "no " + std::string(sensors ? "sensor" : "command") + " signal '" +
                                  left.front() + "' in the signal table (its " +
                                  (sensors ? "sensors" : "commands") + ": " + signal_names(*list) +
                                  ")");
    }
  }
  w.finish();
}

std::vector<daq::ChannelSettings> default_sensor_channels() {
  // Spans: the paper's identification run swings x1 to ~0.19 m (start-up), p_L to ~41 MPa, x2
  // to ~0.9 m/s, x4 to 1.5e-4 m; none of these clip.
  struct Spec {
    const char* unit;
    double span;
  };
  constexpr Spec kSpecs[kSensorCount] = {
      {"m", 0.25}, {"m/s", 2.0}, {"Pa", 5e7}, {"m", 3e-4}, {"N", 5000.0}};
  std::vector<daq::ChannelSettings> out(kSensorCount);
  for (int i = 0; i < kSensorCount; ++i) {
    out[i].name = kSensorNames[i];
    out[i].unit = kSpecs[i].unit;
    out[i].eng_min = -kSpecs[i].span;
    out[i].eng_max = kSpecs[i].span;
    out[i].channel = i;
  }
  return out;
}

std::vector<daq::ChannelSettings> default_command_channels() {
  std::vector<daq::ChannelSettings> out(1);
  out[0].name = "valve_current";
  out[0].unit = "mA";
  out[0].eng_min = -12.0;
  out[0].eng_max = 12.0;
  return out;
}

Expected<void> WireSettings::validate() const {
  Checks c("wire");
  c.range("noise_lsb", noise_lsb, 0.0, 1e4).range("clock_error_ppm", clock_error_ppm, -1e4, 1e4);
  c.range("sensor_delay_us", sensor_delay_us, 0.0, 1e5)
      .range("command_delay_us", command_delay_us, 0.0, 1e5);
  c.range("heartbeat.out_subdevice", heartbeat_out.subdevice, -1, 255)
      .range("heartbeat.out_channel", heartbeat_out.channel, 0, 255)
      .range("heartbeat.in_subdevice", heartbeat_in.subdevice, -1, 255)
      .range("heartbeat.in_channel", heartbeat_in.channel, 0, 255)
      .nested(dds.validate());
  c.that(sensors.size() <= daq::kMaxChannels, "sensors",
         "at most " + std::to_string(daq::kMaxChannels) + " sensor signals");
  c.that(command.size() <= daq::kMaxCommandChannels, "command",
         "at most " + std::to_string(daq::kMaxCommandChannels) + " command signals");
  for (const auto* list : {&sensors, &command}) {
    const std::string dir = list == &sensors ? "wire.sensors." : "wire.command.";
    for (std::size_t i = 0; i < list->size(); ++i) {
      const auto& ch = (*list)[i];
      c.nested(ch.validate(dir + ch.name));
      // One card channel carries one signal.
      for (std::size_t j = 0; j < i; ++j) {
        const auto& other = (*list)[j];
        c.that(
            other.subdevice != ch.subdevice || other.channel != ch.channel,
            dir.substr(5) + ch.name + ".channel",
            "card channel " + std::to_string(ch.channel) + " already carries '" + other.name + "'");
      }
    }
  }
  return c.result();
}

}  // namespace hil::rig
