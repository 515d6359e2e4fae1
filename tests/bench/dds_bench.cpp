// dds_bench: one-way and round-trip latency of a 64-byte sample over Cyclone DDS with the rig's
// QoS (best effort, keep-last 1), ping-pong between two processes: `dds_bench pong` echoes,
// `dds_bench ping` sends at a rate and prints p50/p99/p99.9 as JSON. One-way: the DDS source
// timestamp to the pong's arrival (CLOCK_REALTIME on both sides: exact on one host, across hosts
// as good as their clock sync). scripts/dds_bench.sh runs it beside ddsperf and shm_bench.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <dds/dds.h>
#include <string>
#include <thread>
#include <vector>

#include "core/clock.hpp"
#include "daq/dds/dds_bridge.hpp"
#include "wire_sample.h"

namespace {

using Ping = ehs_hil_msg_dds__Ping64_;
static_assert(sizeof(Ping) == 64, "the benchmark's sample is 64 bytes");

struct Endpoints {
  dds_entity_t domain = 0, participant = 0, writer = 0, reader = 0, waitset = 0;
};

Endpoints open(int domain_id, const std::string& iface, const std::vector<std::string>& peers,
               bool ping) {
  Endpoints e;
  e.domain = dds_create_domain(static_cast<dds_domainid_t>(domain_id),
                               hil::daq::dds_domain_config(iface, peers).c_str());
  e.participant = dds_create_participant(static_cast<dds_domainid_t>(domain_id), nullptr, nullptr);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t t_ping = dds_create_topic(e.participant, &ehs_hil_msg_dds__Ping64__desc,
                                               "hil_bench_ping", qos, nullptr);
  const dds_entity_t t_pong = dds_create_topic(e.participant, &ehs_hil_msg_dds__Ping64__desc,
                                               "hil_bench_pong", qos, nullptr);
  e.writer = dds_create_writer(e.participant, ping ? t_ping : t_pong, qos, nullptr);
  e.reader = dds_create_reader(e.participant, ping ? t_pong : t_ping, qos, nullptr);
  dds_delete_qos(qos);
  e.waitset = dds_create_waitset(e.participant);
  dds_waitset_attach(e.waitset, dds_create_readcondition(e.reader, DDS_ANY_STATE), 0);
  return e;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode, iface;
  std::vector<std::string> peers;
  int domain = 0, count = 5000;
  double rate_hz = 1000.0, seconds = 30.0;
  CLI::App app{"64-byte DDS ping-pong with the rig's QoS", "dds_bench"};
  app.add_option("mode", mode, "ping or pong")->required()->check(CLI::IsMember({"ping", "pong"}));
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--interface", iface, "Network interface");
  app.add_option("--peer", peers, "Unicast peer (repeatable)");
  app.add_option("--count", count, "Pings to send")->capture_default_str();
  app.add_option("--rate", rate_hz, "Pings a second")->capture_default_str();
  app.add_option("--seconds", seconds, "pong: how long to serve")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const bool ping = mode == "ping";
  Endpoints e = open(domain, iface, peers, ping);
  if (e.participant < 0 || e.writer < 0 || e.reader < 0) {
    std::fprintf(stderr, "dds_bench: cannot set up DDS: %s\n", dds_strretcode(e.participant));
    return 2;
  }
  Ping s{};
  void* buf[1] = {&s};
  dds_sample_info_t info[1];
  if (!ping) {  // echo, with the one-way latency of the ping in the pad
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      dds_waitset_wait(e.waitset, nullptr, 0, DDS_MSECS(100));
      while (dds_take(e.reader, buf, info, 1, 1) > 0) {
        if (!info[0].valid_data) continue;
        const double one_way_us = static_cast<double>(dds_time() - info[0].source_timestamp) * 1e-3;
        std::memcpy(s.pad, &one_way_us, sizeof one_way_us);
        dds_write(e.writer, &s);
      }
    }
    dds_delete(e.participant);
    dds_delete(e.domain);
    return 0;
  }
  // One thread, as a control loop would use it: send, wait for the echo (up to 10 ms), then
  // wait for the next period. A warm-up ping (seq 0) until the path works both ways.
  std::vector<double> rtt, one_way;
  auto await_echo = [&](std::uint64_t seq) {
    const dds_time_t give_up = dds_time() + DDS_MSECS(10);
    while (dds_time() < give_up) {
      dds_waitset_wait(e.waitset, nullptr, 0, DDS_MSECS(10));
      while (dds_take(e.reader, buf, info, 1, 1) > 0) {
        if (info[0].valid_data && s.seq == seq) return true;
      }
    }
    return false;
  };
  bool warm = false;
  for (int i = 0; i < 200 && !warm; ++i) {
    s.seq = 0;
    s.stamp_ns = hil::monotonic_ns();
    dds_write(e.writer, &s);
    warm = await_echo(0);
    if (!warm) std::this_thread::sleep_for(std::chrono::milliseconds(40));
  }
  if (!warm) {
    std::fprintf(stderr, "dds_bench: no pong answered within 10 s\n");
    return 1;
  }
  const auto period = std::chrono::duration<double>(1.0 / rate_hz);
  auto next = std::chrono::steady_clock::now();
  for (int i = 1; i <= count; ++i) {
    s.seq = static_cast<std::uint64_t>(i);
    const std::int64_t sent_ns = hil::monotonic_ns();
    s.stamp_ns = sent_ns;
    dds_write(e.writer, &s);
    if (await_echo(static_cast<std::uint64_t>(i))) {
      rtt.push_back(static_cast<double>(hil::monotonic_ns() - sent_ns) * 1e-3);
      double ow = 0.0;
      std::memcpy(&ow, s.pad, sizeof ow);
      one_way.push_back(ow);
    }
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  std::printf(
      "{\"samples\":%zu,\"sent\":%d,\"one_way_us\":{\"p50\":%.1f,\"p99\":%.1f,\"p99.9\":%.1f},"
      "\"round_trip_us\":{\"p50\":%.1f,\"p99\":%.1f,\"p99.9\":%.1f}}\n",
      rtt.size(), count, percentile(one_way, 0.5), percentile(one_way, 0.99),
      percentile(one_way, 0.999), percentile(rtt, 0.5), percentile(rtt, 0.99),
      percentile(rtt, 0.999));
  // (ddsperf reports half the round trip: compare it with round_trip_us / 2.)
  dds_delete(e.participant);
  dds_delete(e.domain);
  return 0;
}
