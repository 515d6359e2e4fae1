#pragma once
// Telemetry and events leave the real-time loop through lock-free SPSC rings; a non-real-time
// writer thread drains them, formats CSV rows and log lines, feeds the live scope's tap (spdlog
// formats on the calling thread, so it is only ever called here), and counts what was lost when a
// ring was full.
#include <spdlog/spdlog.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/expected.hpp"
#include "recording/record_layout.hpp"
#include "rig/scope_tap.hpp"
#include "shm/spsc_ring.hpp"

namespace hil::rig {

/// An event from the loop: fixed-size, formatted later by the writer thread.
struct Event {
  enum Level : std::uint8_t { kInfo, kWarn, kError };
  Level level = kInfo;
  double t_s = 0.0;    ///< rig time
  double value = 0.0;  ///< event-specific number
  char text[96] = {};  ///< static description
};

/// @rt Builds an event without allocating (text truncated to fit).
inline Event make_event(Event::Level level, double t_s, const char* text,
                        double value = 0.0) noexcept {
  Event e;
  e.level = level;
  e.t_s = t_s;
  e.value = value;
  // Truncation is the intent: a bounded copy, always terminated by the zeroed tail.
  for (std::size_t i = 0; text != nullptr && i + 1 < sizeof(e.text) && text[i] != '\0'; ++i) {
    e.text[i] = text[i];
  }
  return e;
}

/// The set-up side of the recorder: opens the CSV and the log; owns the writer thread.
template <typename Record>
class Recorder {
 public:
  static constexpr std::size_t kRecordRing = 1 << 14;  // 16 s of 1 kHz records in flight
  static constexpr std::size_t kEventRing = 256;
  static constexpr std::size_t kBatchBudgetBytes = std::size_t{256} << 20;
  using Format = std::function<void(std::FILE*, const Record&)>;
  using Values = void (*)(ScopeFrame&, const Record&);

  /// The live scope's tap: every `every`-th record written also goes there, as numbers.
  struct Tap {
    std::unique_ptr<ScopeTap> tap;  ///< null: no tap
    Values values = nullptr;
    std::uint64_t every = 10;
  };

  /// The recordings beside (or instead of) the CSV, and how a record becomes their words.
  struct Recordings {
    std::vector<std::unique_ptr<recording::RecordSink>> sinks;
    void (*words)(recording::RecordWords&, const Record&) = nullptr;
  };

  /// @nonrt csv_path gets header then one line per record ("": no CSV); events go to logger
  /// and to the recordings.
  static Expected<std::unique_ptr<Recorder>> open(const std::string& csv_path,
                                                  const std::string& header, Format format,
                                                  std::shared_ptr<spdlog::logger> logger,
                                                  Tap tap = {}, Recordings recordings = {}) {
    std::FILE* f = nullptr;
    if (!csv_path.empty()) {
      f = std::fopen(csv_path.c_str(), "w");
      if (f == nullptr) {
        return fail("cannot write telemetry file " + csv_path + ": " + std::strerror(errno));
      }
    }
    std::unique_ptr<Recorder> r(new Recorder(f, std::move(format), std::move(logger)));
    r->tap_ = std::move(tap);
    r->recordings_ = std::move(recordings);
    if (f != nullptr) {
      std::fputs(header.c_str(), f);
      std::fputc('\n', f);
    }
    r->thread_ = std::thread([p = r.get()] { p->run(); });
    return r;
  }
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;
  ~Recorder() { stop(); }

  /// @rt Queues a record; false (and counted) if the ring is full.
  bool try_push(const Record& rec) noexcept {
    if (records_w_.try_push(rec) == shm::ChannelStatus::kOk) return true;
    lost_records_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  /// @nonrt Lock-step: the next `records` records go to a batch reserved now and are formatted
  /// by stop(), after the loop, so that no formatting competes with the two loops for their
  /// cores. False (the records then take the ring) if the batch would exceed kBatchBudgetBytes.
  bool reserve_batch(std::size_t records) {
    if (records > kBatchBudgetBytes / sizeof(Record)) return false;
    // Value-initialized: every page is touched now, not by a page fault per 4 kB in the loop.
    batch_.reset(new Record[records]());
    batch_capacity_ = records;
    batch_size_ = 0;
    return true;
  }
  /// @nonrt Queues a record, waiting for room: lock-step runs, which outpace the writer and
  /// must lose nothing to stay a pure function of the seed (never used in real time). In a
  /// batch, the copy into reserved memory neither waits nor allocates.
  void push_waiting(const Record& rec) {
    if (batch_) {
      if (batch_size_ < batch_capacity_) {
        batch_[batch_size_++] = rec;
      } else {
        lost_records_.fetch_add(1, std::memory_order_relaxed);  // more than reserved
      }
      return;
    }
    while (records_w_.try_push(rec) != shm::ChannelStatus::kOk) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  /// @rt Queues an event; false (and counted) if the ring is full.
  bool event(const Event& e) noexcept {
    if (events_w_.try_push(e) == shm::ChannelStatus::kOk) return true;
    lost_events_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  /// @nonrt Drains everything, flushes and closes the CSV; idempotent. The recordings stay
  /// open for what comes after the loop (close_recordings: the summary).
  void stop() {
    if (!thread_.joinable()) return;
    stop_.store(true, std::memory_order_release);
    thread_.join();
    for (std::size_t i = 0; i < batch_size_; ++i) write_record(batch_[i]);
    written_.fetch_add(batch_size_, std::memory_order_relaxed);
    batch_.reset();
    batch_size_ = batch_capacity_ = 0;
    for (auto& s : recordings_.sinks) s->flush();
    if (file_ != nullptr) std::fclose(file_);
    file_ = nullptr;
    logger_->flush();
  }
  /// @nonrt After stop(): the recordings get the attachments (the summary) and their index,
  /// and close. Each failure is returned, naming its file.
  std::vector<Error> close_recordings(const std::vector<recording::Attachment>& attachments) {
    stop();
    std::vector<Error> errors;
    for (auto& s : recordings_.sinks) {
      if (auto ok = s->close(attachments); !ok) errors.push_back(ok.error());
    }
    recordings_.sinks.clear();
    return errors;
  }
  [[nodiscard]] std::uint64_t lost_records() const noexcept { return lost_records_.load(); }
  [[nodiscard]] std::uint64_t lost_events() const noexcept { return lost_events_.load(); }
  [[nodiscard]] std::uint64_t written_records() const noexcept { return written_.load(); }

 private:
  Recorder(std::FILE* f, Format format, std::shared_ptr<spdlog::logger> logger)
      : file_(f),
        format_(std::move(format)),
        logger_(std::move(logger)),
        records_(std::make_unique<RecordRing>()),
        events_(std::make_unique<EventRing>()),
        records_w_(records_.get()),
        records_r_(records_.get()),
        events_w_(events_.get()),
        events_r_(events_.get()) {
    if (file_ != nullptr) std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  }
  // Each drain's rows and log lines reach the files at once, so that the record of a process
  // that is killed (SIGKILL: no exit handlers, its stdio buffer lost) runs to within a drain of
  // its end; with stdio's buffer only (glibc's 4 kB: given no buffer, setvbuf keeps its own
  // size) the file ended up to 4 kB early, and the info events since the last warning were lost.
  void run() {
    for (;;) {
      const bool last = stop_.load(std::memory_order_acquire);
      const std::uint64_t before = written_.load(std::memory_order_relaxed);
      if (drain() || written_.load(std::memory_order_relaxed) != before) {
        if (file_ != nullptr) std::fflush(file_);
        for (auto& s : recordings_.sinks) s->flush();
        logger_->flush();
      }
      if (last) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    drain();
  }
  /// Whether any event was logged.
  bool drain() {
    records_r_.drain([this](const auto& f) {
      write_record(f.payload);
      if (tap_.tap && written_.load(std::memory_order_relaxed) % tap_.every == 0) {
        ScopeFrame s;
        tap_.values(s, f.payload);
        tap_.tap->push(s);
      }
      written_.fetch_add(1, std::memory_order_relaxed);
    });
    bool logged = false;
    events_r_.drain([this, &logged](const auto& f) {
      logged = true;
      const Event& e = f.payload;
      const auto lvl = e.level == Event::kError  ? spdlog::level::err
                       : e.level == Event::kWarn ? spdlog::level::warn
                                                 : spdlog::level::info;
      logger_->log(lvl, "t={:.6f}s {} ({})", e.t_s, e.text, e.value);
      for (auto& s : recordings_.sinks) s->event(e.t_s, e.level, e.value, e.text);
    });
    return logged;
  }
  void write_record(const Record& rec) {
    if (file_ != nullptr) format_(file_, rec);
    if (!recordings_.sinks.empty() && recordings_.words != nullptr) {
      recordings_.words(words_, rec);
      for (auto& s : recordings_.sinks) s->record(words_.word.data());
    }
  }

  // Reject when full: a lost record is counted, never overwritten under the writer's feet.
  using RecordRing = shm::SpscRingStorage<Record, kRecordRing, shm::FullPolicy::kReject>;
  using EventRing = shm::SpscRingStorage<Event, kEventRing, shm::FullPolicy::kReject>;
  std::FILE* file_;
  Format format_;
  std::shared_ptr<spdlog::logger> logger_;
  std::unique_ptr<RecordRing> records_;
  std::unique_ptr<EventRing> events_;
  shm::RingWriter<RecordRing> records_w_;
  shm::RingReader<RecordRing> records_r_;
  shm::RingWriter<EventRing> events_w_;
  shm::RingReader<EventRing> events_r_;
  Tap tap_;
  Recordings recordings_;
  recording::RecordWords words_;
  std::unique_ptr<Record[]> batch_;  // lock-step: the loop thread fills it, stop() formats it
  std::size_t batch_size_ = 0, batch_capacity_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> lost_records_{0}, lost_events_{0}, written_{0};
  std::thread thread_;
};

}  // namespace hil::rig
