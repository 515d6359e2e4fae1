#include "daq/dds/dds_bridge.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <dds/dds.h>
#include <mutex>
#include <optional>
#include <thread>
#include <time.h>

#include "core/checks.hpp"
#include "core/clock.hpp"
#include "core/histogram.hpp"
#include "core/thread_priority.hpp"
#include "daq/dds/dds_table.hpp"
#include "daq/dds/playout_clock.hpp"
#include "daq/virtual_wire.hpp"
#include "wire_sample.h"

namespace hil::daq {

bool dds_available() noexcept { return true; }

namespace {

using Sample = ehs_hil_msg_dds__AnalogSample_;

// The network latencies of received samples, for percentiles: 1 us bins up to 100 ms.
using LatencyHistogram = Histogram<100000>;

}  // namespace

struct DdsBridge::Impl {
  std::unique_ptr<VirtualWire> wire;     // the far side of the loop's private wire
  std::vector<ChannelSettings> inbound;  // the channels of the samples we receive
  std::uint64_t table = 0;               // our signal table's fingerprint
  std::string table_text;                // and its text (signal_table_text)
  std::string peer_table_text;           // a peer's of another fingerprint, once read (m)
  TableTopics tables;                    // ours published; a peer's read by the receiver
  bool quantize = true;
  std::string out_topic, in_topic;
  dds_entity_t domain = 0, participant = 0, writer = 0, reader = 0, waitset = 0;
  dds_entity_t in_topic_entity = 0, out_topic_entity = 0;
  std::atomic<bool> stop{false};
  std::thread sender, receiver;
  mutable std::mutex m;  // counters and histogram, between the receiver and counters()
  DdsCounters counts;
  LatencyHistogram latency;
  std::FILE* csv = nullptr;
  // The controller's commands name the plant sample they were computed from by its stamp on
  // this process's wire (its arrival); the plant knows it by its own stamp. The receiver keeps
  // the pairs, the sender translates.
  struct StampPair {
    std::atomic<std::int64_t> local{0}, remote{0};
  };
  std::array<StampPair, 64> stamps;
  std::atomic<std::uint64_t> stamp_next{0};
  std::optional<PlayoutClock> playout;  // the jitter buffer (wire.dds.playout)
  bool realtime = false;                // its threads and the engine's run SCHED_FIFO

  ~Impl() {
    stop = true;
    if (sender.joinable()) sender.join();
    if (receiver.joinable()) receiver.join();
    if (participant > 0) dds_delete(participant);
    if (domain > 0) dds_delete(domain);
    if (csv != nullptr) std::fclose(csv);
  }

  bool valid(const Sample& s) const {
    return sample_fits(s.count, s.digital, s.physical, inbound, quantize);
  }

  // The peer's published table of fingerprint f, once it is there, to name what differs.
  void read_peer_table(std::uint64_t f) {
    if (std::lock_guard<std::mutex> l(m); !peer_table_text.empty()) return;
    std::string text = tables.read_peer(f);
    std::lock_guard<std::mutex> l(m);
    peer_table_text = std::move(text);
  }

  std::int64_t remote_stamp_of(std::int64_t local) const {
    for (const auto& p : stamps) {
      if (p.local.load(std::memory_order_acquire) == local) {
        return p.remote.load(std::memory_order_relaxed);
      }
    }
    return 0;
  }

  // Waits for the loop's next frame without making the loop pay for a wake-up: a futex wake
  // is a system call in the loop, and in a VM a cross-core wake-up costs tens of microseconds
  // (docs/benchmarks.md). The loop writes once a period, so
  // the sender sleeps until just before the next frame is due and polls it in; only a frame
  // that does not come then (a stall, the start) is waited for on the doorbell.
  bool await_frame(std::uint64_t last, std::int64_t& expected_ns) {
    if (expected_ns > 0) {
      const std::int64_t wake = expected_ns - kLeadNs;
      timespec ts{static_cast<time_t>(wake / 1'000'000'000),
                  static_cast<long>(wake % 1'000'000'000)};
      if (wake > monotonic_ns()) clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      const std::int64_t give_up = expected_ns + kPollNs;
      while (!wire->peer_wrote(last) && monotonic_ns() < give_up) {
      }
    }
    if (!wire->peer_wrote(last) && !wire->wait_peer_write(last, 100'000'000)) {
      expected_ns = 0;
      return false;
    }
    return true;
  }
  static constexpr std::int64_t kLeadNs = 60'000;   // the loops' write jitter here, mostly
  static constexpr std::int64_t kPollNs = 150'000;  // then the doorbell
  std::int64_t period_ns = 1'000'000;

  void send_loop() {
    std::uint64_t last = 0;
    std::int64_t expected_ns = 0;
    while (!stop) {
      if (!await_frame(last, expected_ns)) continue;
      AnalogFrame f{};
      const shm::SampleInfo info = wire->read_raw(f);
      if (info.status != shm::ChannelStatus::kOk || info.seq == last) continue;
      last = info.seq;
      // The next frame is due a period after this one was written (its stamp: the loop's
      // clock, which is ours), not after we woke up to it.
      expected_ns = info.stamp_ns + period_ns;
      Sample s{};
      s.seq = info.seq;
      s.stamp_ns = info.stamp_ns;
      s.source_stamp_ns = f.source_stamp_ns != 0 ? remote_stamp_of(f.source_stamp_ns) : 0;
      s.count = f.count;
      s.digital = f.digital;
      s.table = table;
      for (std::size_t i = 0; i < kMaxChannels; ++i) s.physical[i] = f.physical[i];
      if (dds_write(writer, &s) == DDS_RETCODE_OK) {
        std::lock_guard<std::mutex> l(m);
        ++counts.sent;
      }
    }
  }

  void receive_loop() {
    Sample sample{};
    void* samples[1] = {&sample};
    dds_sample_info_t info[1];
    dds_attach_t triggered[4];
    while (!stop) {
      dds_waitset_wait(waitset, triggered, 4, DDS_MSECS(100));
      // The engine's events: the peer missed its deadline, or its writer lost liveliness.
      dds_requested_deadline_missed_status_t dl{};
      dds_liveliness_changed_status_t lv{};
      dds_inconsistent_topic_status_t it{};
      dds_get_requested_deadline_missed_status(reader, &dl);
      dds_get_liveliness_changed_status(reader, &lv);
      dds_get_inconsistent_topic_status(in_topic_entity, &it);
      {
        std::lock_guard<std::mutex> l(m);
        counts.deadline_missed += dl.total_count_change;
        counts.liveliness_lost += lv.not_alive_count_change;
        counts.inconsistent_topic += it.total_count_change;
      }
      for (;;) {
        const dds_return_t n = dds_take(reader, samples, info, 1, 1);
        if (n <= 0) break;
        if (!info[0].valid_data) continue;
        const std::int64_t arrived = monotonic_ns();
        const double latency_us = static_cast<double>(dds_time() - info[0].source_timestamp) * 1e-3;
        if (sample.table != table) {  // another table: its channels mean other signals
          read_peer_table(sample.table);
          std::lock_guard<std::mutex> l(m);
          ++counts.table_mismatch;
          counts.peer_table = sample.table;
          continue;
        }
        if (!valid(sample)) {
          std::lock_guard<std::mutex> l(m);
          ++counts.rejected;
          continue;
        }
        AnalogFrame f{};
        f.count = sample.count;
        f.digital = sample.digital;
        f.source_stamp_ns = sample.source_stamp_ns;
        for (std::size_t i = 0; i < kMaxChannels; ++i) f.physical[i] = sample.physical[i];
        // On this process's wire the sample is stamped with its source instant on our clock,
        // and the wire plays it out the configured delay after that (PlayoutClock); without
        // playout it appears at its arrival.
        PlayoutClock::Verdict v{true, false, arrived};
        if (playout) v = playout->accept(sample.stamp_ns, arrived);
        if (!v.take) {
          std::lock_guard<std::mutex> l(m);
          ++counts.reordered;
          continue;
        }
        auto& pair = stamps[stamp_next.fetch_add(1) % stamps.size()];
        pair.remote.store(sample.stamp_ns, std::memory_order_relaxed);
        pair.local.store(v.stamp_ns, std::memory_order_release);
        wire->write_raw(f, v.stamp_ns);
        std::lock_guard<std::mutex> l(m);
        ++counts.received;
        if (v.late) ++counts.late;
        latency.add(latency_us);
        if (csv != nullptr) {
          std::fprintf(csv, "%llu,%lld,%lld,%.1f,%d\n", static_cast<unsigned long long>(sample.seq),
                       static_cast<long long>(arrived), static_cast<long long>(v.stamp_ns),
                       latency_us, v.late ? 1 : 0);
        }
      }
    }
  }
};

namespace {
constexpr std::int32_t kReaderDepth = 8;  // samples: 8 periods of a late reader thread
}  // namespace

DdsBridge::DdsBridge(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DdsBridge::~DdsBridge() = default;

Expected<std::unique_ptr<DdsBridge>> DdsBridge::start(
    const DdsSettings& dds, const std::string& instance, const std::string& local_segment,
    shm::Side loop_side, const std::vector<ChannelSettings>& loop_inputs,
    const std::vector<ChannelSettings>& loop_outputs, std::int64_t period_ns,
    std::int64_t watchdog_ns, std::int64_t playout_delay_ns, int thread_priority,
    const std::string& latency_csv) {
  auto impl = std::make_unique<Impl>();
  // The engine's threads are only asked for it when it would be granted (a thread the engine
  // cannot schedule as configured fails the domain).
  const int priority =
      thread_priority > 0 && fifo_priority_allowed(thread_priority) ? thread_priority : 0;
  impl->realtime = priority > 0;
  impl->period_ns = period_ns;
  if (dds.playout) impl->playout.emplace(dds.synchronized_clocks, playout_delay_ns);
  const bool loop_is_plant = loop_side == shm::Side::kPlant;
  const shm::Side bridge_side = loop_is_plant ? shm::Side::kController : shm::Side::kPlant;
  // The bridge's inputs are the loop's outputs and the other way round.
  // Every frame the bridge puts on the wire wakes the loop's side.
  WireOptions options;
  options.wake_peer = true;
  auto wire =
      loop_is_plant
          ? VirtualWire::open(local_segment, bridge_side, loop_outputs, loop_inputs, 0, options)
          : VirtualWire::create(local_segment, bridge_side, loop_outputs, loop_inputs, 0, options);
  if (!wire) return wire.error();
  impl->wire = std::move(*wire);
  impl->inbound = loop_inputs;
  impl->table = loop_is_plant ? signal_table_fingerprint(loop_outputs, loop_inputs)
                              : signal_table_fingerprint(loop_inputs, loop_outputs);
  impl->table_text = loop_is_plant ? signal_table_text(loop_outputs, loop_inputs)
                                   : signal_table_text(loop_inputs, loop_outputs);
  impl->quantize = dds.quantize;
  impl->out_topic = dds_topic(dds, instance, loop_is_plant);
  impl->in_topic = dds_topic(dds, instance, !loop_is_plant);
  if (!latency_csv.empty()) {
    impl->csv = std::fopen(latency_csv.c_str(), "w");
    if (impl->csv == nullptr) return fail("cannot write " + latency_csv);
    std::fputs("seq,arrival_ns,source_ns,network_latency_us,late\n", impl->csv);
  }
  auto dds_fail = [&](const char* what, dds_return_t rc) {
    return fail(std::string("wire.dds: ") + what + ": " + dds_strretcode(rc));
  };
  impl->domain = dds_create_domain(static_cast<dds_domainid_t>(dds.domain_id),
                                   dds_domain_config(dds.interface, dds.peers, priority).c_str());
  if (impl->domain < 0) return dds_fail("domain (interface, peers)", impl->domain);
  impl->participant =
      dds_create_participant(static_cast<dds_domainid_t>(dds.domain_id), nullptr, nullptr);
  if (impl->participant < 0) return dds_fail("participant", impl->participant);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_deadline(qos, watchdog_ns);
  dds_qset_liveliness(qos, DDS_LIVELINESS_AUTOMATIC, watchdog_ns);
  impl->out_topic_entity = dds_create_topic(impl->participant, &ehs_hil_msg_dds__AnalogSample__desc,
                                            impl->out_topic.c_str(), qos, nullptr);
  impl->in_topic_entity = dds_create_topic(impl->participant, &ehs_hil_msg_dds__AnalogSample__desc,
                                           impl->in_topic.c_str(), qos, nullptr);
  if (impl->out_topic_entity < 0 || impl->in_topic_entity < 0) {
    dds_delete_qos(qos);
    return dds_fail("topic", std::min(impl->out_topic_entity, impl->in_topic_entity));
  }
  impl->writer = dds_create_writer(impl->participant, impl->out_topic_entity, qos, nullptr);
  // What goes on the network is the latest sample (the writer keeps one), but the reader keeps
  // a few: its thread may take them a period or two late (a loop holds the core it wanted), and
  // with one kept a sample overwritten before it is taken is never played out (the local wire
  // then holds the one before), and a third participant's bad sample could displace a good one
  // unchecked.
  // History is not a requested/offered policy: a keep-last-1 peer (a probe, ROS 2) still matches.
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, kReaderDepth);
  impl->reader = dds_create_reader(impl->participant, impl->in_topic_entity, qos, nullptr);
  dds_delete_qos(qos);
  if (impl->writer < 0) return dds_fail("writer", impl->writer);
  if (impl->reader < 0) return dds_fail("reader", impl->reader);
  // Each host's table, once, for a peer with another to name what differs.
  impl->tables.open(impl->participant, impl->out_topic, impl->in_topic, impl->table,
                    impl->table_text);
  impl->waitset = dds_create_waitset(impl->participant);
  const dds_entity_t data = dds_create_readcondition(impl->reader, DDS_ANY_STATE);
  dds_set_status_mask(impl->reader, DDS_DATA_AVAILABLE_STATUS |
                                        DDS_REQUESTED_DEADLINE_MISSED_STATUS |
                                        DDS_LIVELINESS_CHANGED_STATUS);
  if (impl->waitset < 0 || data < 0 || dds_waitset_attach(impl->waitset, data, 0) < 0 ||
      dds_waitset_attach(impl->waitset, impl->reader, 1) < 0) {
    return fail("wire.dds: waitset");
  }
  Impl* p = impl.get();
  impl->sender = std::thread([p, priority] {
    set_fifo_priority(priority);
    p->send_loop();
  });
  impl->receiver = std::thread([p, priority] {
    set_fifo_priority(priority);
    p->receive_loop();
  });
  return std::unique_ptr<DdsBridge>(new DdsBridge(std::move(impl)));
}

DdsCounters DdsBridge::counters() const {
  std::lock_guard<std::mutex> l(impl_->m);
  DdsCounters c = impl_->counts;
  c.latency_p50_us = impl_->latency.percentile(0.50);
  c.latency_p99_us = impl_->latency.percentile(0.99);
  c.latency_max_us = impl_->latency.max();
  c.latency_samples = impl_->latency.count();
  return c;
}

bool DdsBridge::realtime() const { return impl_->realtime; }

std::string DdsBridge::refusal() const {
  const DdsCounters c = counters();
  if (c.table_mismatch == 0) return "";
  std::string peer;
  {
    std::lock_guard<std::mutex> l(impl_->m);
    peer = impl_->peer_table_text;
  }
  return table_refusal(c.table_mismatch, c.peer_table, impl_->table, impl_->table_text, peer);
}

std::string DdsBridge::describe() const {
  return "publishes " + impl_->out_topic + ", subscribes " + impl_->in_topic;
}

}  // namespace hil::daq
