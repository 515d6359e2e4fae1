// host_weather: the weather of a shared VM host, made on purpose, to see what the real-time
// tests do in it. On each core a SCHED_FIFO 99 thread takes the core away from everything else
// now and then, as a host that deschedules a vCPU does: storms (bursts longer than the rig's
// period, so its loops stall) alternate with calmer spells (bursts shorter than a period: late
// wake-ups that are not stalls). Every duration is drawn uniformly from its range, from a
// recorded seed. Needs root for SCHED_FIFO; without it the bursts are ordinary threads and say so.
//
//   host_weather --seconds 900                        # storms and calmer spells (the default)
//   host_weather --seconds 900 --calm-ms 0,0          # storms only: nothing left to measure
#include <CLI/CLI.hpp>
#include <sched.h>

#include <chrono>
#include <cstdio>
#include <pthread.h>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

struct Range {
  double lo_ms = 0.0, hi_ms = 0.0;
};

/// One kind of spell: gaps between bursts, the bursts, and how long the spell lasts.
struct Spell {
  Range gap, burst, length;
};

struct Weather {
  Spell storm{{3.0, 15.0}, {1.0, 4.0}, {100.0, 400.0}};
  Spell calm{{1.0, 4.0}, {0.05, 0.6}, {300.0, 1500.0}};
  double seconds = 60.0;
  unsigned seed = 1;
};

Range parse_range(const std::string& text) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) throw CLI::ValidationError("expected LO,HI in ms: " + text);
  Range r{std::stod(text.substr(0, comma)), std::stod(text.substr(comma + 1))};
  if (!(r.lo_ms >= 0.0 && r.hi_ms >= r.lo_ms)) {
    throw CLI::ValidationError("expected 0 <= LO <= HI: " + text);
  }
  return r;
}

void spin_for(Clock::duration d) {
  const auto end = Clock::now() + d;
  while (Clock::now() < end) {
  }
}

Clock::duration ms(double v) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(v));
}

void weather_on(int core, const Weather& w) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(core, &set);
  (void)pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  sched_param sp{};
  sp.sched_priority = 99;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0) {
    std::fprintf(stderr,
                 "host_weather: core %d: no SCHED_FIFO (needs root): its bursts are "
                 "ordinary time slices, not stalls\n",
                 core);
  }
  std::mt19937_64 rng(w.seed * 1000003u + static_cast<unsigned>(core));
  auto draw = [&rng](Range r) {
    return std::uniform_real_distribution<double>(r.lo_ms, r.hi_ms)(rng);
  };
  const auto end = Clock::now() + ms(w.seconds * 1e3);
  for (bool storm = true; Clock::now() < end; storm = !storm) {
    const Spell& s = storm ? w.storm : w.calm;
    const auto spell_end = std::min(end, Clock::now() + ms(draw(s.length)));
    while (Clock::now() < spell_end) {
      std::this_thread::sleep_for(ms(draw(s.gap)));
      spin_for(ms(draw(s.burst)));
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  Weather w;
  std::string storm_gap = "3,15", storm_burst = "1,4", storm_len = "100,400";
  std::string calm_gap = "1,4", calm_burst = "0.05,0.6", calm_len = "300,1500";
  int cores = static_cast<int>(std::thread::hardware_concurrency());
  CLI::App app{"host_weather: a VM host's stalls on every core, made on purpose"};
  app.add_option("--seconds", w.seconds, "how long")->check(CLI::PositiveNumber);
  app.add_option("--seed", w.seed, "of every duration drawn");
  app.add_option("--cores", cores, "cores 0..N-1")->check(CLI::PositiveNumber);
  app.add_option("--storm-gap-ms", storm_gap, "LO,HI: between bursts in a storm");
  app.add_option("--storm-burst-ms", storm_burst, "LO,HI: a burst in a storm");
  app.add_option("--storm-ms", storm_len, "LO,HI: a storm's length");
  app.add_option("--calm-gap-ms", calm_gap, "LO,HI: between bursts in a calmer spell");
  app.add_option("--calm-burst-ms", calm_burst, "LO,HI: a burst in a calmer spell");
  app.add_option("--calm-ms", calm_len, "LO,HI: a calmer spell's length (0,0: storms only)");
  try {
    app.parse(argc, argv);
    w.storm = {parse_range(storm_gap), parse_range(storm_burst), parse_range(storm_len)};
    w.calm = {parse_range(calm_gap), parse_range(calm_burst), parse_range(calm_len)};
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {  // std::stod on a bad number
    std::fprintf(stderr, "host_weather: bad range: %s\n", e.what());
    return 2;
  }
  std::printf(
      "host_weather: %d cores for %.0f s, seed %u; storms: gaps %s ms, bursts %s ms, "
      "lasting %s ms; calmer spells: gaps %s ms, bursts %s ms, lasting %s ms\n",
      cores, w.seconds, w.seed, storm_gap.c_str(), storm_burst.c_str(), storm_len.c_str(),
      calm_gap.c_str(), calm_burst.c_str(), calm_len.c_str());
  std::fflush(stdout);
  std::vector<std::thread> threads;
  for (int c = 0; c < cores; ++c) threads.emplace_back([c, &w] { weather_on(c, w); });
  for (auto& t : threads) t.join();
  return 0;
}
