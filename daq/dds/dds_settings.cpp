// The DDS wire's settings and what follows from them: the topics and the engine's domain
// configuration (built with or without Cyclone DDS).
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "core/checks.hpp"
#include "daq/dds/dds_bridge.hpp"

namespace hil::daq {

Expected<void> DdsSettings::validate() const {
  Checks c("wire.dds");
  c.range("domain_id", domain_id, 0, 232);  // the RTPS port mapping allows 0..232
  const bool chars_ok = std::all_of(topic_prefix.begin(), topic_prefix.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '/';
  });
  c.that(chars_ok && !topic_prefix.empty() && topic_prefix.front() != '/' &&
             topic_prefix.back() != '/',
         "topic_prefix", "letters, digits, '_' and '/', without a leading or trailing '/'");
  for (const auto& p : peers) c.that(!p.empty() && p.size() < 256, "peers", "empty peer address");
  c.that(interface.size() < 64, "interface", "an interface name");
  return c.result();
}

std::string dds_topic(const DdsSettings& dds, const std::string& instance, bool sensors) {
  // DDS (and ROS 2) names take letters, digits, '_' and '/': an instance's '-' becomes '_'.
  std::string name = instance;
  std::replace(name.begin(), name.end(), '-', '_');
  return dds.topic_prefix + "/" + name + (sensors ? "/sensors" : "/command");
}

std::string dds_domain_config(const std::string& interface, const std::vector<std::string>& peers,
                              int realtime_priority) {
  std::string x = "<CycloneDDS><Domain id=\"any\"><General>";
  if (!interface.empty()) {
    x += "<Interfaces><NetworkInterface name=\"" + interface + "\"/></Interfaces>";
  }
  x += "</General>";
  if (realtime_priority > 0) {
    // One receive thread, recv, takes every socket and delivers best-effort samples to the
    // reader (with several, their names recvUC/recvMC cannot be configured); dq.user, if used,
    // and tev (deadline, liveliness) come after it.
    x += "<Internal><MultipleReceiveThreads>false</MultipleReceiveThreads></Internal><Threads>";
    for (const char* name : {"recv", "dq.user", "tev"}) {
      x += std::string("<Thread name=\"") + name +
           "\"><Scheduling><Class>realtime</Class><Priority>" + std::to_string(realtime_priority) +
           "</Priority></Scheduling></Thread>";
    }
    x += "</Threads>";
  }
  if (!peers.empty()) {  // unicast discovery needs a participant index per process
    x += "<Discovery><ParticipantIndex>auto</ParticipantIndex><Peers>";
    for (const auto& p : peers) x += "<Peer address=\"" + p + "\"/>";
    x += "</Peers></Discovery>";
  }
  return x + "</Domain></CycloneDDS>";
}

std::uint64_t signal_table_fingerprint(const std::vector<ChannelSettings>& sensors,
                                       const std::vector<ChannelSettings>& command) {
  std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a, 64 bits
  const auto mix = [&](const std::string& text) {
    for (unsigned char c : text) {
      h ^= c;
      h *= 0x100000001b3ull;
    }
    h ^= 0xff;  // a field separator no text holds
    h *= 0x100000001b3ull;
  };
  char span[64];
  for (const auto* list : {&sensors, &command}) {
    mix(list == &sensors ? "sensor" : "command");
    for (const auto& c : *list) {
      mix(c.name);
      mix(c.unit);
      std::snprintf(span, sizeof span, "%.17g/%.17g", c.eng_min, c.eng_max);
      mix(span);
      mix(range_name(c.range));
    }
  }
  return h;
}

std::string fingerprint_text(std::uint64_t f) {
  char text[24];
  std::snprintf(text, sizeof text, "0x%016llx", static_cast<unsigned long long>(f));
  return text;
}

}  // namespace hil::daq
