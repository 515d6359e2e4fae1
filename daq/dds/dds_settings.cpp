// The DDS wire's settings and what follows from them: the topics and the engine's domain
// configuration (built with or without Cyclone DDS).
#include <algorithm>
#include <cctype>
#include <cmath>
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

std::string signal_table_text(const std::vector<ChannelSettings>& sensors,
                              const std::vector<ChannelSettings>& command) {
  std::string out;
  char span[80];
  for (const auto* list : {&sensors, &command}) {
    for (const auto& c : *list) {
      std::snprintf(span, sizeof span, "%.9g..%.9g", c.eng_min, c.eng_max);
      out += std::string(list == &sensors ? "sensor " : "command ") + c.name + " [" + c.unit +
             "] " + span + " " + range_name(c.range) + "\n";
    }
  }
  return out;
}

namespace {
// "sensor load_force" -> "[N] -5000..5000 pm10v", in order.
std::vector<std::pair<std::string, std::string>> table_lines(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    const std::string line = text.substr(at, end - at);
    const std::size_t name_end = line.find(' ', line.find(' ') + 1);
    if (name_end != std::string::npos)
      out.emplace_back(line.substr(0, name_end), line.substr(name_end + 1));
    at = end + 1;
  }
  return out;
}
}  // namespace

std::string signal_table_difference(const std::string& ours, const std::string& theirs) {
  const auto a = table_lines(ours), b = table_lines(theirs);
  std::string out;
  const auto add = [&out](const std::string& what) { out += (out.empty() ? "" : "; ") + what; };
  // A signal's place among its direction's, from 1 (the wire channel's order).
  const auto place = [](const auto& lines, auto at) {
    const std::string dir = at->first.substr(0, at->first.find(' '));
    return std::count_if(
               lines.begin(), at,
               [&](const auto& l) { return l.first.compare(0, dir.size() + 1, dir + " ") == 0; }) +
           1;
  };
  const auto quoted = [](const std::string& key) {
    const std::size_t sp = key.find(' ');
    return key.substr(0, sp) + " '" + key.substr(sp + 1) + "'";
  };
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto it =
        std::find_if(b.begin(), b.end(), [&](const auto& l) { return l.first == a[i].first; });
    if (it == b.end()) {
      add(quoted(a[i].first) + " only here");
    } else if (it->second != a[i].second) {
      add(quoted(a[i].first) + ": here " + a[i].second + ", on the peer " + it->second);
    } else if (place(a, a.begin() + static_cast<long>(i)) != place(b, it)) {
      add(quoted(a[i].first) + " in another place (here " +
          std::to_string(place(a, a.begin() + static_cast<long>(i))) + ", on the peer " +
          std::to_string(place(b, it)) + ")");
    }
  }
  for (const auto& l : b) {
    if (std::none_of(a.begin(), a.end(), [&](const auto& m) { return m.first == l.first; })) {
      add(quoted(l.first) + " only on the peer");
    }
  }
  return out;
}

std::string table_refusal(std::uint64_t count, std::uint64_t peer_fingerprint,
                          std::uint64_t fingerprint, const std::string& ours,
                          const std::string& theirs) {
  const std::string differs = theirs.empty() ? "the peer published no table to compare"
                                             : signal_table_difference(ours, theirs);
  return "wire.dds: " + std::to_string(count) +
         " samples refused from a peer with another signal table (its fingerprint " +
         fingerprint_text(peer_fingerprint) + ", this host's " + fingerprint_text(fingerprint) +
         "; " + differs + "): both hosts need the same [[signals]] (docs/signals.md)";
}

bool sample_fits(std::uint32_t count, std::uint32_t digital, const double* physical,
                 const std::vector<ChannelSettings>& inbound, bool quantize) {
  if (count != inbound.size() || (digital & ~1u) != 0) return false;
  for (std::size_t i = 0; i < inbound.size(); ++i) {
    const double v = physical[i];
    if (!std::isfinite(v)) return false;
    // Beyond what the peer's DAC can hold (a quantized wire) or its channel's span (not).
    double lo = inbound[i].eng_min, hi = inbound[i].eng_max;
    if (quantize) {
      const PhysicalSpan p = span_of(inbound[i].range);
      lo = p.min;
      hi = p.max;
    }
    const double slack = 1e-9 * (hi - lo);
    if (v < std::min(lo, hi) - slack || v > std::max(lo, hi) + slack) return false;
  }
  return true;
}

std::string fingerprint_text(std::uint64_t f) {
  char text[24];
  std::snprintf(text, sizeof text, "0x%016llx", static_cast<unsigned long long>(f));
  return text;
}

}  // namespace hil::daq
