#include "rig/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>

#include "core/cpu_relax.hpp"

namespace hil::rig {
namespace {

// Touch a stack region now so that page faults do not happen in the loop.
[[gnu::noinline]] void prefault_stack() {
  constexpr std::size_t kBytes = 512 * 1024;
  unsigned char buf[kBytes];
  std::memset(buf, 0, kBytes);
  asm volatile("" : : "r"(buf) : "memory");  // keep the writes
}

std::string errno_text() { return std::strerror(errno); }

}  // namespace

Expected<RtEnvironment> RtEnvironment::apply(const RtRequest& req) {
  RtEnvironment env;
  RtReport& r = env.report_;
  utsname u{};
  if (uname(&u) == 0) {
    r.kernel = u.release;
    const std::string v = u.version;
    r.preemption = v.find("PREEMPT_RT") != std::string::npos        ? "PREEMPT_RT"
                   : v.find("PREEMPT_DYNAMIC") != std::string::npos ? "PREEMPT_DYNAMIC"
                   : v.find("PREEMPT") != std::string::npos         ? "PREEMPT"
                                                                    : "none";
  }
  if (req.core >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(req.core, &set);
    if (sched_setaffinity(0, sizeof(set), &set) == 0) {
      r.pinned = true;
      r.core = req.core;
    } else {
      r.warnings.push_back("cannot pin to core " + std::to_string(req.core) + ": " + errno_text());
    }
  }
  // Once per process: MCL_FUTURE locks what is mapped later, and a second call would walk every
  // page again (a sweep's worker starts a run per case, with the heap the cases before left).
  static bool locked = false;
  if (locked || mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    locked = true;
    r.memory_locked = true;
  } else {
    r.warnings.push_back("mlockall failed (" + errno_text() +
                         "): page faults may add latency; raise RLIMIT_MEMLOCK or run as root");
  }
  prefault_stack();
  if (req.realtime) {
    sched_param sp{};
    sp.sched_priority = req.priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
      r.sched_fifo = true;
      r.priority = req.priority;
    } else {
      r.warnings.push_back("SCHED_FIFO priority " + std::to_string(req.priority) + " refused (" +
                           errno_text() +
                           "): running with normal scheduling; grant CAP_SYS_NICE "
                           "or an rtprio limit");
    }
    // Holding 0 in cpu_dma_latency keeps the CPU out of deep idle states while the file is open.
    env.dma_fd_ = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    if (env.dma_fd_ >= 0) {
      const std::int32_t zero = 0;
      if (::write(env.dma_fd_, &zero, sizeof(zero)) == sizeof(zero)) {
        r.dma_latency_held = true;
      } else {
        r.warnings.push_back("cannot write /dev/cpu_dma_latency: " + errno_text());
      }
    } else {
      r.warnings.push_back("cannot open /dev/cpu_dma_latency (" + errno_text() +
                           "): deep idle states may add wake-up latency");
    }
  }
  if (r.preemption != "PREEMPT_RT" && req.realtime) {
    r.warnings.push_back("kernel " + r.kernel + " is not PREEMPT_RT (" + r.preemption +
                         "): latency tails will be longer than on a real-time kernel");
  }
  if (req.strict) {
    const bool missing = (req.core >= 0 && !r.pinned) || !r.memory_locked ||
                         (req.realtime && (!r.sched_fifo || !r.dma_latency_held));
    if (missing) {
      std::string all;
      for (const auto& w : r.warnings) all += "\n  " + w;
      return fail("--strict-rt: real-time set-up incomplete:" + all);
    }
  }
  return env;
}

RtEnvironment::~RtEnvironment() {
  if (dma_fd_ >= 0) ::close(dma_fd_);
}

void TimingStats::record(std::int64_t latency_ns, std::int64_t exec_ns,
                         std::int64_t period_ns) noexcept {
  const std::int64_t lat = count_cycle(latency_ns, period_ns);
  ++timed_;
  max_exec_ns_ = std::max(max_exec_ns_, exec_ns);
  sum_exec_ns_ += static_cast<double>(exec_ns);
  if (lat + exec_ns > period_ns) ++overruns_;
}

void TimingStats::record_untimed(std::int64_t latency_ns, std::int64_t period_ns) noexcept {
  count_cycle(latency_ns, period_ns);
}

std::int64_t TimingStats::count_cycle(std::int64_t latency_ns, std::int64_t period_ns) noexcept {
  ++cycles_;
  const std::int64_t lat = std::max<std::int64_t>(0, latency_ns);
  // Whole microseconds, as the bins are wide: the same bin as the nanoseconds would give.
  latency_us_.add(static_cast<double>(lat / 1000));
  max_latency_ns_ = std::max(max_latency_ns_, lat);
  if (lat > 100'000) ++late_100us_;
  if (lat > 1'000'000) ++late_1ms_;
  const bool stalled = lat > period_ns || skip_pending_;
  if (stalled && !in_stall_) ++stalls_;
  in_stall_ = stalled;
  skip_pending_ = false;
  return lat;
}

void sleep_until(std::int64_t t_ns) noexcept {
  const timespec ts = to_timespec(t_ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void wait_until(std::int64_t t_ns, std::int64_t spin_ns) noexcept {
  if (spin_ns > 0)
    sleep_until(t_ns - spin_ns);
  else
    sleep_until(t_ns);
  while (monotonic_ns() < t_ns) cpu_relax();
}

std::int64_t PeriodicTimer::wait(TimingStats& stats) noexcept {
  const std::int64_t now = monotonic_ns();
  if (now > next_ns_ + period_ns_) {
    // Behind by whole periods: skip them instead of running a burst of late cycles.
    const std::int64_t behind = (now - next_ns_) / period_ns_;
    next_ns_ += behind * period_ns_;
    stats.add_skipped(static_cast<std::uint64_t>(behind));
  }
  wait_until(next_ns_, spin_ns_);
  const std::int64_t deadline = next_ns_;
  next_ns_ += period_ns_;
  return deadline;
}

}  // namespace hil::rig
