// shm_bench: latency of the rig's shared-memory channels between two processes pinned to
// cores 0 and 1, beside baselines measured in the same run: one cache line (the hardware
// floor), boost::lockfree::spsc_queue placed in a Boost.Interprocess segment, a pipe, and -
// when built against Debian's iceoryx (scripts/setup.sh --bench) - an iceoryx 2 publisher and
// subscriber with busy-polling take(), the benchmark starting `iox-roudi -m off` itself.
// Prints p50/p99/p99.9/max of the one-way latency (writer paced at 10 kHz) and of the ping-pong
// round trip, as a table or as JSON (--json). Figures, not a test.
#include <boost/interprocess/mapped_region.hpp>
#include <boost/interprocess/shared_memory_object.hpp>
#include <boost/lockfree/spsc_queue.hpp>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "core/clock.hpp"
#include "core/cpu_relax.hpp"
#include "shm/sampled_signal.hpp"
#include "shm/spsc_ring.hpp"

#ifdef HIL_HAVE_ICEORYX
#include <sys/mman.h>

#include <csignal>
#include <fcntl.h>
#include <grp.h>
#include <optional>
#include <spawn.h>

#include "iceoryx_hoofs/log/logmanager.hpp"
#include "iceoryx_posh/popo/publisher.hpp"
#include "iceoryx_posh/popo/subscriber.hpp"
#include "iceoryx_posh/runtime/posh_runtime.hpp"
#endif

using namespace hil;
namespace bip = boost::interprocess;

namespace {

// 48 bytes of payload: with the ring's sequence number and stamp, a 64-byte frame.
struct Payload {
  std::int64_t sent_ns;
  std::uint64_t n;
  std::uint64_t pad[4];
};
static_assert(sizeof(shm::Stamped<Payload>) == 64);
struct Frame64 {  // the same 64 bytes for the baselines
  std::int64_t sent_ns;
  std::uint64_t n;
  std::uint64_t pad[6];
};

struct alignas(64) CacheLine {
  std::atomic<std::uint64_t> seq{0};
  std::atomic<std::int64_t> sent_ns{0};
};

constexpr std::size_t kCap = 1024;
using BoostQueue = boost::lockfree::spsc_queue<Frame64, boost::lockfree::capacity<kCap>>;

// Everything both processes share, in one Boost.Interprocess segment. Direction ab is written
// only by the parent, ba only by the child (one-way runs on ba, ping-pong goes ab and back ba):
// each ring and channel keeps a single writer process, as in the rig.
struct Shared {
  CacheLine line_ab, line_ba;
  using Ring = shm::SpscRingStorage<Payload, kCap, shm::FullPolicy::kReject>;
  Ring ring_ab, ring_ba;
  shm::SampledSignalStorage<Payload, 4> sig_ab, sig_ba;
  BoostQueue boost_ab, boost_ba;
  alignas(64) std::atomic<int> phase{0};
  std::atomic<int> child_ready{0};
};

void pin(int core) {
  cpu_set_t s;
  CPU_ZERO(&s);
  CPU_SET(core, &s);
  sched_setaffinity(0, sizeof(s), &s);
}

void cpu_pause() { hil::cpu_relax(); }

// A transport: send and a non-blocking receive, per direction; prepare runs in each process
// before the transport's turn (connection set-up that must happen after the fork).
struct Transport {
  std::string name;
  std::function<void(int dir, std::int64_t sent, std::uint64_t n)> send;
  std::function<bool(int dir, std::int64_t& sent, std::uint64_t& n)>
      recv;  // true if a frame arrived
  std::function<void(bool parent)> prepare = [](bool) {};
};

struct Stats {
  double p50, p99, p999, max;
};
Stats stats(std::vector<double>& v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double p) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))];
  };
  return {at(0.5), at(0.99), at(0.999), v.back()};
}

}  // namespace

int main(int argc, char** argv) {
  bool json = false;
  long oneway = 20000, pingpong = 100000;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--json") == 0)
      json = true;
    else if (std::strcmp(argv[i], "--quick") == 0)
      oneway = 2000, pingpong = 10000;
    else {
      std::fprintf(stderr, "usage: shm_bench [--json] [--quick]\n");
      return 2;
    }
  }
  const std::string seg_name = "ehs-hil-bench-" + std::to_string(getpid());
  bip::shared_memory_object::remove(seg_name.c_str());
  bip::shared_memory_object obj(bip::create_only, seg_name.c_str(), bip::read_write,
                                bip::permissions(0600));
  obj.truncate(sizeof(Shared) + 4096);
  bip::mapped_region region(obj, bip::read_write);
  auto* sh = new (region.get_address()) Shared{};
  int pipe_ab[2], pipe_ba[2];
  if (pipe(pipe_ab) != 0 || pipe(pipe_ba) != 0) return 1;

  // Per-process handles (cached indices live here, not in shared memory).
  shm::RingWriter<Shared::Ring> rw_ab(&sh->ring_ab), rw_ba(&sh->ring_ba);
  shm::RingReader<Shared::Ring> rr_ab(&sh->ring_ab), rr_ba(&sh->ring_ba);
  shm::SampledSignalWriter<Payload, 4> sw_ab(&sh->sig_ab), sw_ba(&sh->sig_ba);
  shm::SampledSignalReader<Payload, 4> sr_ab(&sh->sig_ab), sr_ba(&sh->sig_ba);
  std::uint64_t line_seen[2] = {0, 0};

  std::vector<Transport> ts;
  ts.push_back({"cache_line (floor)",
                [&](int d, std::int64_t s, std::uint64_t n) {
                  auto& l = d == 0 ? sh->line_ab : sh->line_ba;
                  l.sent_ns.store(s, std::memory_order_relaxed);
                  l.seq.store(n, std::memory_order_release);
                },
                [&](int d, std::int64_t& s, std::uint64_t& n) {
                  auto& l = d == 0 ? sh->line_ab : sh->line_ba;
                  n = l.seq.load(std::memory_order_acquire);
                  if (n == line_seen[d]) return false;
                  line_seen[d] = n;
                  s = l.sent_ns.load(std::memory_order_relaxed);
                  return true;
                }});
  ts.push_back({"hil::shm SPSC ring",
                [&](int d, std::int64_t s, std::uint64_t n) {
                  Payload p{s, n, {}};
                  while ((d == 0 ? rw_ab : rw_ba).try_push(p, s) != shm::ChannelStatus::kOk)
                    cpu_pause();
                },
                [&](int d, std::int64_t& s, std::uint64_t& n) {
                  shm::Stamped<Payload> f;
                  if ((d == 0 ? rr_ab : rr_ba).try_pop(f) != shm::ChannelStatus::kOk) return false;
                  s = f.payload.sent_ns;
                  n = f.payload.n;
                  return true;
                }});
  ts.push_back({"hil::shm latest-value",
                [&](int d, std::int64_t s, std::uint64_t n) {
                  (d == 0 ? sw_ab : sw_ba).write(Payload{s, n, {}}, s);
                },
                [&](int d, std::int64_t& s, std::uint64_t& n) {
                  Payload p;
                  const auto i = (d == 0 ? sr_ab : sr_ba).read(p);
                  if (i.status != shm::ChannelStatus::kOk || !i.fresh) return false;
                  s = p.sent_ns;
                  n = p.n;
                  return true;
                }});
  ts.push_back({"boost::lockfree spsc (shm)",
                [&](int d, std::int64_t s, std::uint64_t n) {
                  Frame64 f{s, n, {}};
                  while (!(d == 0 ? sh->boost_ab : sh->boost_ba).push(f)) cpu_pause();
                },
                [&](int d, std::int64_t& s, std::uint64_t& n) {
                  Frame64 f;
                  if (!(d == 0 ? sh->boost_ab : sh->boost_ba).pop(f)) return false;
                  s = f.sent_ns;
                  n = f.n;
                  return true;
                }});
  ts.push_back({"pipe (blocking)",
                [&](int d, std::int64_t s, std::uint64_t n) {
                  Frame64 f{s, n, {}};
                  if (write(d == 0 ? pipe_ab[1] : pipe_ba[1], &f, sizeof(f)) != sizeof(f)) _exit(5);
                },
                [&](int d, std::int64_t& s, std::uint64_t& n) {
                  Frame64 f;
                  if (read(d == 0 ? pipe_ab[0] : pipe_ba[0], &f, sizeof(f)) != sizeof(f))
                    return false;
                  s = f.sent_ns;
                  n = f.n;
                  return true;
                }});

#ifdef HIL_HAVE_ICEORYX
  // iceoryx 2: RouDi started here, one publisher per direction, subscribers busy-polling take().
  pid_t roudi = -1;
  const bool iox_segments_before = access("/dev/shm/iceoryx_mgmt", F_OK) == 0;
  {
    const char* argv_roudi[] = {"iox-roudi", "-m", "off", "-l", "off", nullptr};
    posix_spawn_file_actions_t quiet;
    posix_spawn_file_actions_init(&quiet);
    posix_spawn_file_actions_addopen(&quiet, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&quiet, 2, "/dev/null", O_WRONLY, 0);
    if (posix_spawnp(&roudi, "iox-roudi", &quiet, nullptr, const_cast<char* const*>(argv_roudi),
                     environ) != 0) {
      roudi = -1;
    }
    posix_spawn_file_actions_destroy(&quiet);
  }
  std::optional<iox::popo::Publisher<Frame64>> iox_pub;
  std::optional<iox::popo::Subscriber<Frame64>> iox_sub;
  if (roudi > 0) {
    usleep(500'000);  // RouDi's start-up
    ts.push_back(
        {"iceoryx 2 pub/sub (take)",
         [&](int, std::int64_t s, std::uint64_t n) {
           while (iox_pub->publishCopyOf(Frame64{s, n, {}}).has_error()) cpu_pause();
         },
         [&](int, std::int64_t& s, std::uint64_t& n) {
           bool got = false;
           iox_sub->take().and_then([&](const auto& sample) {
             s = sample->sent_ns;
             n = sample->n;
             got = true;
           });
           return got;
         },
         [&](bool parent) {
           iox::log::LogManager::GetLogManager().SetDefaultLogLevel(iox::log::LogLevel::kWarn);
           const std::string app = parent ? "hil-bench-a" : "hil-bench-b";
           iox::runtime::PoshRuntime::initRuntime(
               iox::RuntimeName_t(iox::cxx::TruncateToCapacity, app.c_str(), app.size()));
           iox::popo::SubscriberOptions so;
           so.queueCapacity = 256;
           iox_pub.emplace(iox::capro::ServiceDescription{"hil", "bench", parent ? "ab" : "ba"});
           iox_sub.emplace(iox::capro::ServiceDescription{"hil", "bench", parent ? "ba" : "ab"},
                           so);
           while (!iox_pub->hasSubscribers() ||
                  iox_sub->getSubscriptionState() != iox::SubscribeState::SUBSCRIBED) {
             usleep(1000);
           }
         }});
  }
#endif

  // Child: core 1. For each transport: paced one-way writer, then ping-pong echo.
  const pid_t child = fork();
  if (child == 0) {
    pin(1);
    for (std::size_t t = 0; t < ts.size(); ++t) {
      while (sh->phase.load() != static_cast<int>(2 * t + 1)) cpu_pause();
      ts[t].prepare(false);
      sh->child_ready.store(static_cast<int>(t + 1));
      std::int64_t next = monotonic_ns();
      for (long n = 1; n <= oneway; ++n) {
        next += 100'000;  // 10 kHz
        while (monotonic_ns() < next) cpu_pause();
        ts[t].send(1, monotonic_ns(), static_cast<std::uint64_t>(n));
      }
      while (sh->phase.load() != static_cast<int>(2 * t + 2)) cpu_pause();
      std::int64_t s;
      std::uint64_t got = 0;
      for (long n = 1; n <= pingpong; ++n) {
        const auto want = static_cast<std::uint64_t>(oneway + n);
        while (!ts[t].recv(0, s, got) || got != want) cpu_pause();
        ts[t].send(1, s, got);
      }
    }
#ifdef HIL_HAVE_ICEORYX
    iox_sub.reset();
    iox_pub.reset();
    std::exit(0);  // static destructors deregister the iceoryx runtime from RouDi
#else
    _exit(0);
#endif
  }
  pin(0);
  std::vector<std::pair<Stats, Stats>> results;
  for (std::size_t t = 0; t < ts.size(); ++t) {
    std::vector<double> ow, rt;
    ow.reserve(oneway);
    rt.reserve(pingpong);
    sh->phase.store(static_cast<int>(2 * t + 1));
    ts[t].prepare(true);
    while (sh->child_ready.load() != static_cast<int>(t + 1)) cpu_pause();
    std::int64_t s;
    std::uint64_t got = 0;
    // Latest-value transports may lose a frame when the reader is preempted: stop at the last.
    while (got != static_cast<std::uint64_t>(oneway)) {
      if (!ts[t].recv(1, s, got)) {
        cpu_pause();
        continue;
      }
      ow.push_back((monotonic_ns() - s) / 1e3);
    }
    sh->phase.store(static_cast<int>(2 * t + 2));
    for (long n = 1; n <= pingpong; ++n) {
      const auto id = static_cast<std::uint64_t>(oneway + n);
      const std::int64_t t0 = monotonic_ns();
      ts[t].send(0, t0, id);
      while (!ts[t].recv(1, s, got) || got != id) cpu_pause();
      rt.push_back((monotonic_ns() - t0) / 1e3);
    }
    results.push_back({stats(ow), stats(rt)});
    if (!json) std::fprintf(stderr, "  %s done\n", ts[t].name.c_str());
  }
  waitpid(child, nullptr, 0);
  bip::shared_memory_object::remove(seg_name.c_str());

  if (json) {
    std::printf("{\"frame_bytes\":64,\"cores\":[0,1],\"oneway_rate_hz\":10000,\"transports\":[");
    for (std::size_t t = 0; t < ts.size(); ++t) {
      const auto& [o, r] = results[t];
      std::printf(
          "%s{\"name\":\"%s\",\"oneway_us\":{\"p50\":%.3f,\"p99\":%.3f,\"p999\":%.3f,\"max\":%.3f},"
          "\"roundtrip_us\":{\"p50\":%.3f,\"p99\":%.3f,\"p999\":%.3f,\"max\":%.3f}}",
          t ? "," : "", ts[t].name.c_str(), o.p50, o.p99, o.p999, o.max, r.p50, r.p99, r.p999,
          r.max);
    }
    std::printf("]}\n");
  } else {
    std::printf(
        "64-byte frames, processes pinned to cores 0 and 1; one-way paced at 10 kHz (%ld), "
        "ping-pong (%ld)\n",
        oneway, pingpong);
    std::printf("%-28s %38s   %38s\n", "", "one-way us: p50 p99 p99.9 max",
                "round trip us: p50 p99 p99.9 max");
    for (std::size_t t = 0; t < ts.size(); ++t) {
      const auto& [o, r] = results[t];
      std::printf("%-28s %9.3f %9.3f %9.3f %9.1f   %9.3f %9.3f %9.3f %9.1f\n", ts[t].name.c_str(),
                  o.p50, o.p99, o.p999, o.max, r.p50, r.p99, r.p999, r.max);
    }
  }
#ifdef HIL_HAVE_ICEORYX
  // Stopped by its pid with SIGKILL: a graceful RouDi shutdown would signal (and after a delay
  // kill) every process still registered, this one included. Its segments (management, and
  // payload named after the user's group) are removed if this run created them.
  iox_sub.reset();
  iox_pub.reset();
  if (roudi > 0) {
    std::fflush(stdout);
    kill(roudi, SIGKILL);
    waitpid(roudi, nullptr, 0);
    if (!iox_segments_before) {
      shm_unlink("/iceoryx_mgmt");
      if (const group* g = getgrgid(getgid())) shm_unlink(("/" + std::string(g->gr_name)).c_str());
    }
  }
#endif
  return 0;
}
