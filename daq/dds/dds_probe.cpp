// dds_probe: a third participant on a rig's DDS domain. It subscribes to both topics of a rig
// instance and counts what it sees (what any other DDS or ROS 2 tool would see), or publishes
// malformed samples on one of them (a NaN, a value beyond the range, a wrong channel count, or
// a sample of another type under the same topic name), to check that the rig rejects and counts
// them. Prints one JSON line.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <dds/dds.h>
#include <string>
#include <thread>
#include <vector>

#include "daq/dds/dds_bridge.hpp"
#include "wire_sample.h"

int main(int argc, char** argv) {
  hil::daq::DdsSettings dds;
  std::string instance = "default", inject, direction = "command";
  double seconds = 1.0, rate_hz = 1000.0, deadline_ms = 20.0;
  std::string table_text = "0";  // the signal table's fingerprint the injected samples carry
  CLI::App app{"A third participant on a rig's DDS domain: counts its samples, or injects bad ones",
               "dds_probe"};
  app.add_option("--instance", instance, "Rig instance (rig.instance)")->capture_default_str();
  app.add_option("--domain", dds.domain_id, "DDS domain id (wire.dds.domain_id)")
      ->capture_default_str();
  app.add_option("--interface", dds.interface, "Network interface");
  app.add_option("--peer", dds.peers, "Unicast peer (repeatable)");
  app.add_option("--seconds", seconds, "How long")->capture_default_str();
  app.add_option("--inject", inject,
                 "Publish bad samples: nan, range, count, type, or table (good values under "
                 "another signal table's fingerprint)")
      ->check(CLI::IsMember({"nan", "range", "count", "type", "table"}));
  app.add_option("--table", table_text,
                 "The rig's signal table fingerprint for the injected samples (as a counting "
                 "run prints it)")
      ->capture_default_str();
  app.add_option("--topic", direction, "Which topic to inject on: command or sensors")
      ->check(CLI::IsMember({"command", "sensors"}))
      ->capture_default_str();
  app.add_option("--rate", rate_hz, "Injected samples a second")->capture_default_str();
  app.add_option("--deadline-ms", deadline_ms,
                 "The deadline and liveliness lease the injector offers (the rig's watchdog; a "
                 "writer offering less than the rig requests is never matched)")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  std::uint64_t table = 0;
  try {
    table = std::stoull(table_text, nullptr, 0);
  } catch (const std::exception&) {
    std::fprintf(stderr, "dds_probe: --table '%s': expected a number such as 0x1f\n",
                 table_text.c_str());
    return 2;
  }
  const dds_entity_t domain =
      dds_create_domain(static_cast<dds_domainid_t>(dds.domain_id),
                        hil::daq::dds_domain_config(dds.interface, dds.peers).c_str());
  const dds_entity_t pp =
      dds_create_participant(static_cast<dds_domainid_t>(dds.domain_id), nullptr, nullptr);
  if (domain < 0 || pp < 0) {
    std::fprintf(stderr, "dds_probe: cannot join domain %d: %s\n", dds.domain_id,
                 dds_strretcode(pp < 0 ? pp : domain));
    return 2;
  }
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  if (!inject.empty()) {
    dds_qset_deadline(qos, DDS_MSECS(deadline_ms));
    dds_qset_liveliness(qos, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(deadline_ms));
    const std::string name = hil::daq::dds_topic(dds, instance, direction == "sensors");
    dds_entity_t writer = 0;
    if (inject == "type") {  // another type under the rig's topic name
      const dds_entity_t t =
          dds_create_topic(pp, &ehs_hil_msg_dds__Ping64__desc, name.c_str(), qos, nullptr);
      writer = dds_create_writer(pp, t, qos, nullptr);
    } else {
      const dds_entity_t t =
          dds_create_topic(pp, &ehs_hil_msg_dds__AnalogSample__desc, name.c_str(), qos, nullptr);
      writer = dds_create_writer(pp, t, qos, nullptr);
    }
    if (writer < 0) {
      std::fprintf(stderr, "dds_probe: writer on %s: %s\n", name.c_str(), dds_strretcode(writer));
      return 2;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // discovery
    unsigned long long sent = 0;
    const auto period = std::chrono::duration<double>(1.0 / rate_hz);
    auto next = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < until) {
      if (inject == "type") {
        ehs_hil_msg_dds__Ping64_ p{};
        p.seq = sent;
        dds_write(writer, &p);
      } else {
        ehs_hil_msg_dds__AnalogSample_ s{};
        s.seq = sent;
        s.count = direction == "sensors" ? 5 : 1;
        s.digital = static_cast<std::uint32_t>(sent & 1u);
        if (inject == "nan") s.physical[0] = std::nan("");
        if (inject == "range") s.physical[0] = 1e6;
        if (inject == "count") s.count = 7;
        s.table = inject == "table" ? table ^ 1u : table;
        dds_write(writer, &s);
      }
      ++sent;
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
    }
    std::printf("{\"injected\":\"%s\",\"topic\":\"%s\",\"sent\":%llu}\n", inject.c_str(),
                name.c_str(), sent);
  } else {
    dds_entity_t readers[2];
    unsigned long long counts[2] = {0, 0};
    for (int i = 0; i < 2; ++i) {
      const std::string name = hil::daq::dds_topic(dds, instance, i == 0);
      const dds_entity_t t =
          dds_create_topic(pp, &ehs_hil_msg_dds__AnalogSample__desc, name.c_str(), qos, nullptr);
      readers[i] = dds_create_reader(pp, t, qos, nullptr);
    }
    ehs_hil_msg_dds__AnalogSample_ sample{};
    std::uint64_t seen_table = 0;
    void* buf[1] = {&sample};
    dds_sample_info_t info[1];
    while (std::chrono::steady_clock::now() < until) {
      for (int i = 0; i < 2; ++i) {
        while (dds_take(readers[i], buf, info, 1, 1) > 0) {
          if (info[0].valid_data) {
            ++counts[i];
            seen_table = sample.table;
          }
        }
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    std::printf("{\"sensors\":%llu,\"command\":%llu,\"table\":\"%s\"}\n", counts[0], counts[1],
                hil::daq::fingerprint_text(seen_table).c_str());
  }
  dds_delete_qos(qos);
  dds_delete(pp);
  dds_delete(domain);
  return 0;
}
