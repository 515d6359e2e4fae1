// The controller loop's pure timing classes: the phase lock on the plant's heartbeat edges
// (EdgePhaseLock), the triggered time base (TriggerGrid) and which plant sample a read found
// (PlantSampleTracker).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "controller/edge_phase_lock.hpp"
#include "controller/plant_sample_tracker.hpp"
#include "controller/read_judge.hpp"
#include "controller/trigger_grid.hpp"

using namespace hil;
using namespace hil::control;

namespace {

// A plant sampling every h from 0 whose sample n is written late by late_ns(n), seen by a
// triggered controller through TriggerGrid; returns own k minus the plant's sample number at
// each counted sample (constant while own time stays on the plant's samples).
template <typename Late>
std::vector<std::int64_t> grid_offsets(int samples, Late late_ns, std::int64_t delay_ns = 200'000) {
  constexpr std::int64_t h = 1'000'000;
  TriggerGrid grid(h, delay_ns);
  std::vector<std::int64_t> offsets;
  std::int64_t k = 0, last_edge = 0;
  for (int n = 1; n < samples; ++n) {
    // An edge is seen when written; a plant catching up writes samples back to back, in order.
    const std::int64_t edge = std::max(n * h + late_ns(n), last_edge + 2'000);
    last_edge = edge;
    const TriggerGrid::Count c = grid.on_edge(edge + delay_ns);
    if (c.periods <= 0) continue;
    k += c.periods;
    // The newest sample written by the read, delay_ns after the edge.
    int newest = n;
    while (newest + 1 < samples &&
           std::max((newest + 1) * h + late_ns(newest + 1), edge) <= edge + delay_ns) {
      ++newest;
    }
    offsets.push_back(k - newest);
  }
  return offsets;
}

int most_common_share_pct(const std::vector<std::int64_t>& v, std::int64_t* mode = nullptr) {
  std::vector<std::int64_t> s = v;
  std::sort(s.begin(), s.end());
  std::size_t best = 0;
  for (std::size_t i = 0, j = 0; i < s.size(); i = j) {
    while (j < s.size() && s[j] == s[i]) ++j;
    if (j - i > best) {
      best = j - i;
      if (mode) *mode = s[i];
    }
  }
  return static_cast<int>(100 * best / s.size());
}

}  // namespace

TEST(EdgePhaseLock, LocksOnTheEarliestOfTheMajorityNotOnTheFirstEdge) {
  constexpr std::int64_t h = 1'000'000;
  std::array<std::int64_t, EdgePhaseLock::kEdges> seen{};
  // The first edge seen 300 us late (a catch-up after a stall), three more back to back after
  // it; the rest on time, seen 5-15 us late: the plant's edges are at multiples of h + 40 us.
  for (std::size_t n = 0; n < seen.size(); ++n) {
    seen[n] = static_cast<std::int64_t>(n + 1) * h + 40'000 + 5'000 +
              500 * static_cast<std::int64_t>(n % 21);
  }
  seen[0] += 300'000;
  for (std::size_t n = 1; n < 4; ++n) seen[n] = seen[0] + static_cast<std::int64_t>(n) * 2'000;
  const EdgePhaseLock::Result r = EdgePhaseLock::lock(seen, h, 20'000);
  ASSERT_TRUE(r.locked);
  // The last edge's period, at the majority's earliest phase (45 us after the plant's grid).
  EXPECT_EQ(r.edge_ns, 20 * h + 45'000 + 500 * 4);
  EXPECT_GT(r.spread_ns, 250'000);
}

TEST(EdgePhaseLock, NoMajorityOnOnePhaseIsNoLock) {
  constexpr std::int64_t h = 1'000'000;
  std::array<std::int64_t, EdgePhaseLock::kEdges> seen{};
  for (std::size_t n = 0; n < seen.size(); ++n) {
    seen[n] = static_cast<std::int64_t>(n + 1) * h + static_cast<std::int64_t>(n) * 47'000 % h;
  }
  EXPECT_FALSE(EdgePhaseLock::lock(seen, h, 20'000).locked);
}

TEST(TriggerGrid, OnTimeEdgesWithJitterCountOnePeriodEach) {
  std::mt19937 rng(3);
  std::exponential_distribution<double> late(1.0 / 20e3);  // poll and wake-up: median 14 us
  std::vector<std::int64_t> lateness(5000);
  for (auto& l : lateness) l = static_cast<std::int64_t>(late(rng));
  const auto off = grid_offsets(5000, [&](int n) { return lateness[n]; });
  std::int64_t mode = -1;
  EXPECT_EQ(most_common_share_pct(off, &mode), 100);
  EXPECT_EQ(mode, 0);
}

TEST(TriggerGrid, APlantFallingBehindAndCatchingUpDoesNotSlipOwnTime) {
  // Twenty times in 6000 samples the plant slows: each sample written 0.2 periods later than
  // the one before, for 8 to 30 samples, then it catches up back to back. Following every edge
  // within a quarter period dragged the grid late with it, and on-time edges after the catch-up
  // were counted a period short: own time a period behind for the rest of the run.
  std::mt19937 rng(11);
  std::vector<std::int64_t> lateness(6000, 0);
  for (int r = 0; r < 20; ++r) {
    const int from = 100 + r * 290;
    const int len = std::uniform_int_distribution<int>(8, 30)(rng);
    for (int i = 0; i < len; ++i) lateness[from + i] = (i + 1) * 200'000;
  }
  const auto off = grid_offsets(6000, [&](int n) { return lateness[n]; });
  // Rows off the constant are those read while the plant was behind; after each catch-up own
  // time is back on the plant's samples (the same offset at the end as at the start).
  std::int64_t mode = -1;
  EXPECT_GT(most_common_share_pct(off, &mode), 90);
  EXPECT_EQ(mode, 0);
  EXPECT_EQ(off.front(), 0);
  EXPECT_EQ(off.back(), 0);
}

TEST(TriggerGrid, FollowsAClockRateErrorAndCountsASilentLine) {
  // A plant clock 500 ppm slow: its edges drift 0.5 us a period; the grid follows (within the
  // poll's jitter) and counts every edge once.
  const auto off = grid_offsets(20000, [](int n) { return static_cast<std::int64_t>(n) * 500; });
  std::int64_t mode = -1;
  EXPECT_EQ(most_common_share_pct(off, &mode), 100);
  EXPECT_EQ(mode, 0);
  TriggerGrid g(1'000'000, 0);
  const TriggerGrid::Count c = g.on_silence();
  EXPECT_EQ(c.periods, 1);
  EXPECT_EQ(c.deadline_ns, 1'000'000);
  // An edge within three quarters of a period of the last sample is passed over.
  EXPECT_LE(g.on_edge(1'700'000).periods, 0);
  EXPECT_EQ(g.on_edge(2'000'000).periods, 1);
}

namespace {

// Two free clocks joined by a heartbeat line: the plant writes beat n at n h plus its wake-up
// jitter (or, stalled, all at once when it resumes); the controller reads at phase + k h (1 +
// clock_error) plus its own. What each read finds, and what the tracker makes of it.
struct BeatWire {
  double h = 1e-3, phase = 0.0, clock_error = 0.0;
  std::mt19937 rng{7};
  std::uint64_t stall_from = 0, stall_to = 0;  // beats written only from stall_to's instant,
  double catch_up_s = 0.0;                     // this far apart
  std::vector<double> written;                 // write time of each beat

  void write_beats(std::size_t n) {
    std::exponential_distribution<double> late(1.0 / 20e-6);  // median 14 us, p99 92 us
    for (std::size_t i = 0; i < n; ++i) {
      double at = static_cast<double>(i) * h + 5e-6 + late(rng);
      if (i >= stall_from && i < stall_to) {
        at = static_cast<double>(stall_to) * h + 5e-6 +
             static_cast<double>(i - stall_from) * catch_up_s;
      }
      if (!written.empty()) at = std::max(at, written.back());  // in order
      written.push_back(at);
    }
  }
  // The newest beat written by time r.
  std::int64_t newest_at(double r) const {
    std::int64_t n = -1;
    for (std::size_t i = 0; i < written.size() && written[i] <= r; ++i)
      n = static_cast<std::int64_t>(i);
    return n;
  }
};

struct TrackerScore {
  int reads = 0, counted = 0, aged = 0, toggled_only = 0, stalled_reads = 0, acted_in_stall = 0;
  int last_misaged = -1;  // the last read whose age was wrong
};

TrackerScore run_tracker(BeatWire& w, int reads, double own_late_mean_s) {
  w.write_beats(static_cast<std::size_t>(reads) + 10);
  PlantSampleTracker tracker({w.h, w.phase, w.clock_error, 0.0, 0.25 * w.h, 0.05 * w.h});
  std::exponential_distribution<double> late(1.0 / own_late_mean_s);
  TrackerScore s;
  std::int64_t last = -1;
  for (int k = 0; k < reads; ++k) {
    const double t = k * w.h;
    const double late_s = late(w.rng);
    const double r = w.phase + t * (1.0 + w.clock_error) + late_s;
    const std::int64_t n = w.newest_at(r);
    const bool toggled = k > 0 && (n % 2) != (last % 2);
    const auto got = tracker.read(t, late_s, toggled);
    const auto expected = static_cast<std::int64_t>(std::floor(r / w.h + 1e-9));
    if (k > 0) {
      ++s.reads;
      s.counted += got.new_samples == n - last;
      s.aged += got.behind == expected - n;
      if (got.behind != expected - n) s.last_misaged = k;
      s.toggled_only += (toggled ? 1 : 0) == n - last;
      const bool in_stall = r > static_cast<double>(w.stall_from + 1) * w.h &&
                            r < static_cast<double>(w.stall_to) * w.h;
      s.stalled_reads += in_stall;
      s.acted_in_stall += in_stall && got.new_samples > 0;
    }
    last = n;
  }
  return s;
}

}  // namespace

TEST(PlantSampleTracker, CountsTheSamplesAsThePhaseCrossesThePlantsInstants) {
  // 100 ppm, the controller's phase starting 0.97 period after the plant's instants and
  // drifting 0.1 us a period: it reaches the next instant after 300 reads, and for hundreds
  // of reads around that the plant's write (5 us + jitter) and our read (+ jitter) race. The
  // line's level alone (toggled: one new sample, else none) misses the double steps and the
  // late writes; the tracker counts them.
  BeatWire w;
  w.phase = 0.97e-3;
  w.clock_error = 100e-6;
  const TrackerScore s = run_tracker(w, 3000, 10e-6);
  std::printf("crossing: %d reads, tracker counted %d and aged %d right; the level alone %d\n",
              s.reads, s.counted, s.aged, s.toggled_only);
  EXPECT_EQ(s.counted, s.reads);
  EXPECT_EQ(s.aged, s.reads);
  EXPECT_LT(s.toggled_only, s.reads - 20);  // the case the tracker is for does occur
}

TEST(PlantSampleTracker, AStalledPlantsSilenceIsNotTakenForNewSamples) {
  // The plant stalls for 10 beats (every other read, by the count, would be "two new
  // samples" on an unchanged level), then writes them back to back.
  BeatWire w;
  w.phase = 0.5e-3;
  w.stall_from = 100;
  w.stall_to = 110;
  const TrackerScore s = run_tracker(w, 300, 5e-6);
  EXPECT_GE(s.stalled_reads, 8);
  EXPECT_EQ(s.acted_in_stall, 0);
  EXPECT_GE(s.counted, s.reads - s.stalled_reads - 1);  // right again after it
}

TEST(PlantSampleTracker, AStallsCatchUpSeenHalfWayIsNotTakenForALatePlant) {
  // The plant writes its 12 missed beats 0.9 period apart, so that reads during the catch-up
  // find it several beats behind, which one bit cannot tell from one; our phase 0.22 period
  // after its instants, where a plant late now and then is plausible. Measured: the last
  // wrong age 1 read after the catch-up (within the run it takes to tell a plant late read after
  // read from our count ahead of it); without that check (the scan of phases, catch-up
  // speeds and stall lengths that found this case): wrong for the rest of the run.
  BeatWire w;
  w.phase = 0.22e-3;
  w.stall_from = 100;
  w.stall_to = 112;
  w.catch_up_s = 0.9e-3;
  const TrackerScore s = run_tracker(w, 400, 5e-6);
  const int caught_up = 112 + 11;
  std::printf("catch-up: last wrong age at read %d (caught up at read %d)\n", s.last_misaged,
              caught_up);
  EXPECT_LT(s.last_misaged, caught_up + 6);
}

TEST(PlantSampleTracker, AReadBehindAPlantWritingLateIsAPeriodOlder) {
  // 1000 ppm fast: our phase falls from 0.3 period by 1 us a read, to the plant's instants
  // after 300 reads; while it is within the plant's write latency of them, each read finds
  // the sample before (a period older than the timing says), then the sample before that.
  BeatWire w;
  w.phase = 0.3e-3;
  w.clock_error = -1000e-6;
  const TrackerScore s = run_tracker(w, 600, 1e-6);
  std::printf("behind: %d reads, tracker counted %d and aged %d right; the level alone %d\n",
              s.reads, s.counted, s.aged, s.toggled_only);
  EXPECT_EQ(s.aged, s.reads);
  EXPECT_EQ(s.counted, s.reads);
}

// The read judgement, case by case: what the law acts on and what the identifier learns from.
TEST(ReadJudge, CleanAndTimelyReadsAndEachWayToLoseThem) {
  constexpr std::int64_t kPeriod = 1'000'000;
  const PlantSampleTracker::Read one{1, 0}, same{0, 0}, two{2, 0}, late_plant{1, 1};
  ReadJudge j(kPeriod);
  // The first read: fresh and clean whatever it found; timely (nothing came before it).
  ReadJudgement r = j.judge(0, 0, true, same, true);
  EXPECT_TRUE(r.fresh && r.acted && r.clean && r.timely);
  r = j.judge(1, 10'000, false, one, true);  // on time (10 us late), one new sample
  EXPECT_TRUE(r.fresh && r.acted && r.clean && r.timely);
  // Our own wake-up later than half a period: not clean; the next read clean but not timely.
  r = j.judge(2, kPeriod / 2 + 1, false, one, true);
  EXPECT_TRUE(r.fresh && r.acted);
  EXPECT_FALSE(r.clean || r.timely);
  r = j.judge(3, 0, false, one, true);
  EXPECT_TRUE(r.clean);
  EXPECT_FALSE(r.timely);
  EXPECT_TRUE(j.judge(4, 0, false, one, true).timely);
  EXPECT_TRUE(j.judge(5, kPeriod / 2, false, one, true).clean);  // exactly half: still on time
  // A period skipped (our own stall): not clean.
  EXPECT_FALSE(j.judge(7, 0, false, one, true).clean);
  EXPECT_TRUE(j.judge(8, 0, false, one, true).clean);
  // The same plant sample again: held (not acted), unless unfit to control with (safe state).
  r = j.judge(9, 0, false, same, true);
  EXPECT_FALSE(r.fresh || r.acted || r.clean);
  r = j.judge(10, 0, false, same, false);
  EXPECT_TRUE(r.acted);
  EXPECT_FALSE(r.fresh);
  // Two new samples at once, or one the plant wrote late: acted on, not learned from.
  r = j.judge(11, 0, false, two, true);
  EXPECT_TRUE(r.fresh && r.acted);
  EXPECT_FALSE(r.clean);
  r = j.judge(12, 0, false, late_plant, true);
  EXPECT_TRUE(r.acted);
  EXPECT_FALSE(r.clean);
  r = j.judge(13, 0, false, one, true);
  EXPECT_TRUE(r.clean);
  EXPECT_FALSE(r.timely);
}
