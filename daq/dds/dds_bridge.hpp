#pragma once
// The wire over the network, on Eclipse Cyclone DDS (wire.kind = "dds"). Each process keeps its
// loop on a virtual wire of its own (a private shared-memory segment: the same DAC/ADC model,
// noise, faults, heartbeat line and no lock in the loop), and a bridge plays the far side of
// that segment: one thread publishes each frame the loop writes as a DDS sample, another takes
// the peer's samples and puts them on the local wire. DDS calls lock and allocate, so only the
// bridge's threads make them.
//
// QoS of both topics: best effort, keep-last 1 (readers keep 8: see start()), a deadline and a
// liveliness lease equal to the watchdog. A peer that stops publishing trips the engine's
// deadline-missed and liveliness-lost events (counted for the summary); nothing new reaches the
// local wire meanwhile, so the peer's heartbeat line stops and the plant's watchdog and the
// controller's plant-lost handling act as on the virtual wire, within the same watchdog time. A
// sample that is not what the peer can send (channel count, a non-finite value, a value beyond the
// channel's range, digital lines beyond the heartbeat) is rejected and counted.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/expected.hpp"
#include "daq/analog_channel.hpp"
#include "daq/dds/dds_settings.hpp"
#include "shm/segment.hpp"

namespace hil::daq {

/// What the bridge counted; the network latency is the DDS source timestamp to the arrival
/// (both CLOCK_REALTIME: exact on one host, across hosts as good as their clock sync).
struct DdsCounters {
  std::uint64_t sent = 0, received = 0, rejected = 0;
  std::uint64_t late = 0;       ///< played out at their arrival, after their playout instant
  std::uint64_t reordered = 0;  ///< older than a sample already played: dropped
  std::uint64_t deadline_missed = 0, liveliness_lost = 0, inconsistent_topic = 0;
  double latency_p50_us = 0.0, latency_p99_us = 0.0, latency_max_us = 0.0;
  std::uint64_t latency_samples = 0;
  /// Samples refused because the writer's host has another signal table, and its fingerprint.
  std::uint64_t table_mismatch = 0;
  std::uint64_t peer_table = 0;
};

/// The signal table's fingerprint both hosts of a DDS wire carry in every sample (FNV-1a over
/// each signal's direction, name, unit, span and range, in wire order): a sample of a host
/// whose table differs is refused, since its channels would mean other signals.
[[nodiscard]] std::uint64_t signal_table_fingerprint(const std::vector<ChannelSettings>& sensors,
                                                     const std::vector<ChannelSettings>& command);
/// "0x..." of a fingerprint, for messages.
[[nodiscard]] std::string fingerprint_text(std::uint64_t f);
/// The table as each host publishes it once on its table topic (<topic>_table, reliable,
/// transient-local), one line a signal in wire order: "sensor load_force [N] -5000..5000
/// pm10v", the fingerprint's fields; for a peer to name what differs.
[[nodiscard]] std::string signal_table_text(const std::vector<ChannelSettings>& sensors,
                                            const std::vector<ChannelSettings>& command);
/// What differs between this host's table text and a peer's, signal by signal ("sensor
/// 'load_force': here [N] -5000..5000 pm10v, on the peer [N] -5000..6000 pm10v"; "only
/// here", "only on the peer", "in another place"); "" if nothing does.
[[nodiscard]] std::string signal_table_difference(const std::string& ours,
                                                  const std::string& theirs);
/// The summary's and the log's refusal of `count` samples of a peer's other table (its text
/// "" if it published none).
[[nodiscard]] std::string table_refusal(std::uint64_t count, std::uint64_t peer_fingerprint,
                                        std::uint64_t fingerprint, const std::string& ours,
                                        const std::string& theirs);
/// A received sample the peer can have sent: its channel count, digital lines and each value
/// finite and within what the peer's DAC holds (quantize) or the channel's span.
[[nodiscard]] bool sample_fits(std::uint32_t count, std::uint32_t digital, const double* physical,
                               const std::vector<ChannelSettings>& inbound, bool quantize);

class DdsBridge {
 public:
  /// @nonrt local_segment: this process's private wire; loop_side: the side the loop plays
  /// (the bridge plays the other). The plant's loop creates the segment before the bridge
  /// starts; for the controller the bridge creates it. outputs/inputs: the loop's channels.
  /// period_ns: how often the loop writes (the controller's period: the heartbeat's).
  /// playout_delay_ns: the delay the local wire gives each received sample after its source
  /// instant (for the late count; the wire holds the samples).
  /// thread_priority: SCHED_FIFO priority of the bridge's threads and of the engine's receive,
  /// delivery and timed-event threads (0: normal priority). They are part of the loop's path
  /// (a sample waits for them), so they run just below the loops: an ordinary load on the
  /// machine then cannot delay a sample by a scheduler's time slice. They are not pinned: a
  /// real-time thread that wakes goes to a core whose loop is not running (pinned to one
  /// loop's core, it waited while that loop spun, up to the whole of the controller's phase
  /// lock).
  /// latency_csv: the network latency of every received sample goes there ("" : nowhere).
  static Expected<std::unique_ptr<DdsBridge>> start(
      const DdsSettings& dds, const std::string& instance, const std::string& local_segment,
      shm::Side loop_side, const std::vector<ChannelSettings>& loop_inputs,
      const std::vector<ChannelSettings>& loop_outputs, std::int64_t period_ns,
      std::int64_t watchdog_ns, std::int64_t playout_delay_ns, int thread_priority,
      const std::string& latency_csv);
  /// @nonrt Whether the last start() got the real-time priority it asked for (else it warned
  /// nothing itself: the caller says so).
  [[nodiscard]] bool realtime() const;
  DdsBridge(const DdsBridge&) = delete;
  DdsBridge& operator=(const DdsBridge&) = delete;
  ~DdsBridge();

  /// @nonrt Why samples were refused as a whole host's ("" : none were): a peer with another
  /// signal table, naming both fingerprints.
  [[nodiscard]] std::string refusal() const;
  /// @nonrt Counters so far (after stop: final).
  [[nodiscard]] DdsCounters counters() const;
  /// @nonrt The topic names, for the log.
  [[nodiscard]] std::string describe() const;

  struct Impl;

 private:
  explicit DdsBridge(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// @nonrt The topic of one direction: <prefix>/<instance>/sensors or .../command (a '-' of the
/// instance name spelled '_').
std::string dds_topic(const DdsSettings& dds, const std::string& instance, bool sensors);

/// @nonrt The Cyclone DDS configuration (XML) of a domain: the interface, the unicast peers and
/// (realtime_priority > 0) SCHED_FIFO at that priority for the engine's receive, delivery and
/// timed-event threads.
std::string dds_domain_config(const std::string& interface, const std::vector<std::string>& peers,
                              int realtime_priority = 0);

/// Whether this build has Cyclone DDS (Debian cyclonedds-dev).
bool dds_available() noexcept;

}  // namespace hil::daq
