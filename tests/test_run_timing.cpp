// The run's timing and the figures of it: SampleClocks and ControllerTiming derived from an
// experiment (its periods, phases and the controller's view of them), the latency histogram and
// the loops' timing statistics.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/histogram.hpp"
#include "experiment/config.hpp"
#include "rig/realtime.hpp"

using namespace hil;
using namespace hil::rig;

namespace {
const std::string kSource = HIL_SOURCE_DIR;
}  // namespace

TEST(SampleClocks, InstantsFramesAndCommandsOfTwoClocks) {
  rig::SampleClocks c;  // 1 ms each, no phase yet
  c.phase_ns = 500'000;
  for (std::uint64_t k = 0; k < 5000; ++k) {
    EXPECT_EQ(c.plant_frame_at(k), k + 1);                // x_k at instant k
    EXPECT_EQ(c.controller_frames_before(k + 1), k + 1);  // its answer acts from sample k+1
  }
  EXPECT_EQ(c.controller_frames_before(0), 0u);
  // The controller 1000 ppm slow: one plant sample missed a second; every plant sample takes
  // the commands written before it, so the two counts agree at each instant.
  c.controller_period_ns = 1'001'000;
  int missed = 0;
  for (std::uint64_t k = 1; k < 5000; ++k) {
    const std::uint64_t step = c.plant_frame_at(k) - c.plant_frame_at(k - 1);
    ASSERT_TRUE(step == 1 || step == 2) << k;
    missed += step == 2;
    // The plant sample after instant k sees k + 1 commands; the one at or before it, k or less.
    const std::uint64_t after = c.plant_frame_at(k);  // frame j + 1 is sample j + 1's index
    EXPECT_EQ(c.controller_frames_before(after), k + 1) << k;
  }
  EXPECT_EQ(missed, 5);  // 5 s at 1000 ppm: five periods
}

TEST(SampleClocks, EachFigureDerivedOnceFromRoundedPeriods) {
  // A third of a millisecond does not round to whole nanoseconds: each period is rounded once,
  // and every other figure is a whole number of those periods (the watchdog was once the
  // product rounded, once the rounded period times the count).
  const std::string adaptive = kSource + "/config/experiments/adaptive.toml";
  auto cfg = rig::load_experiment(
      adaptive, {"experiment.period_s=0.000333333333", "plant.period_s=0.000333333333",
                 "rig.watchdog_periods=3", "wire.clock_error_ppm=1000", "rig.spin_us=12.5",
                 "rig.attach_timeout_s=2.5", "experiment.duration_s=1"});
  ASSERT_TRUE(cfg) << cfg.error().message;
  const rig::SampleClocks c = rig::SampleClocks::of(*cfg);
  EXPECT_EQ(c.period_ns, 333'333);
  EXPECT_EQ(c.plant_period_ns, 333'333);
  EXPECT_EQ(c.watchdog_ns, 3 * 333'333);       // not llround(1e6)
  EXPECT_EQ(c.controller_period_ns, 333'667);  // the rate error on the exact period, rounded
  EXPECT_EQ(c.spin_ns, 12'500);
  EXPECT_EQ(c.attach_timeout_ns, 2'500'000'000);
  EXPECT_EQ(c.controller_samples, 3000u);
  EXPECT_EQ(c.plant_samples, 3000u);
  // Triggered, the controller follows the plant's pulse: no rate error, the trigger's delay.
  auto trig = rig::load_experiment(
      adaptive,
      {"wire.sync=\"triggered\"", "wire.trigger_delay_us=200", "wire.clock_error_ppm=1000"});
  ASSERT_TRUE(trig) << trig.error().message;
  const rig::SampleClocks t = rig::SampleClocks::of(*trig);
  EXPECT_EQ(t.controller_period_ns, t.period_ns);
  EXPECT_EQ(t.phase_ns, 200'000);
}

// Lock-step times one cycle in kTimedEvery: every cycle counts (latency, stalls), the
// execution figures are of the timed ones only.
// The controller's view of the loop's timing, derived once: the phase after the heartbeat edge
// it sees is the configured one; the phase after the plant's sample adds the line's delay (over
// DDS the line comes with the samples); triggered, the trigger's delay and no rate error.
TEST(ControllerTiming, ThePhasesByTheirReferencePointsAndWhatFollowsFromThem) {
  const std::string exp = kSource + "/config/experiments/backstepping_table5.toml";
  const auto free = load_experiment(exp, {"rig.controller_phase=0.5", "wire.clock_error_ppm=100"});
  ASSERT_TRUE(free) << free.error().message;
  const ControllerTiming f = ControllerTiming::of(*free);
  EXPECT_DOUBLE_EQ(f.phase_after_edge_s, 0.5e-3);
  EXPECT_DOUBLE_EQ(f.phase_after_sample_s, 0.5e-3);
  EXPECT_DOUBLE_EQ(f.loop.sample_age_s, 0.5e-3);
  EXPECT_DOUBLE_EQ(f.loop.clock_error, 100e-6);
  EXPECT_DOUBLE_EQ(f.beat.beat_s, 1e-3);
  EXPECT_DOUBLE_EQ(f.beat.first_age_s, 0.5e-3);
  EXPECT_DOUBLE_EQ(f.beat.late_once_s, 0.25e-3);
  // What the loader gave the law is this derivation.
  EXPECT_DOUBLE_EQ(free->control.timing.sample_age_s, f.loop.sample_age_s);
  EXPECT_DOUBLE_EQ(free->control.timing.beat_age_s, f.loop.beat_age_s);
  const auto dds = load_experiment(
      exp, {"rig.controller_phase=0.5", "wire.kind=\"dds\"", "wire.sensor_delay_us=200"});
  ASSERT_TRUE(dds) << dds.error().message;
  const ControllerTiming d = ControllerTiming::of(*dds);
  EXPECT_DOUBLE_EQ(d.phase_after_edge_s, 0.5e-3);
  EXPECT_DOUBLE_EQ(d.phase_after_sample_s, 0.7e-3);
  EXPECT_DOUBLE_EQ(d.loop.sample_age_s, 0.7e-3);
  EXPECT_DOUBLE_EQ(d.loop.sensor_delay_s, 200e-6);
  const auto trig = load_experiment(
      exp, {"wire.sync=\"triggered\"", "wire.trigger_delay_us=300", "wire.clock_error_ppm=100"});
  ASSERT_TRUE(trig) << trig.error().message;
  const ControllerTiming t = ControllerTiming::of(*trig);
  EXPECT_DOUBLE_EQ(t.phase_after_edge_s, 300e-6);
  EXPECT_DOUBLE_EQ(t.loop.clock_error, 0.0);
  // The identifier's noise model from the sensor table: channel i is measurement i.
  const double lsb = 0.5 / 65535.0;  // position: +-0.25 m over 16 bits, 1 LSB of noise
  EXPECT_DOUBLE_EQ(free->control.identification.sensor_noise_rms[0],
                   std::sqrt(lsb * lsb + lsb * lsb / 12.0));
}

// The one histogram of the run's latency figures: percentiles are upper bin edges, never below
// the true percentile; the ends hold what is outside.
TEST(Histogram, PercentilesAreUpperBinEdgesAndTheEndsHoldTheRest) {
  Histogram<10> h;
  EXPECT_EQ(h.percentile(0.5), 0.0);  // no values
  for (double v : {0.2, 1.5, 1.7, 3.9}) h.add(v);
  EXPECT_EQ(h.percentile(0.25), 1.0);  // 0.2 lies in [0, 1)
  EXPECT_EQ(h.percentile(0.5), 2.0);   // the second value, 1.5, in [1, 2)
  EXPECT_EQ(h.percentile(1.0), 4.0);
  h.add(-3.0);
  h.add(1e9);
  EXPECT_EQ(h.bins()[0], 2u);
  EXPECT_EQ(h.bins()[9], 1u);
  EXPECT_EQ(h.count(), 6u);
  EXPECT_EQ(h.max(), 1e9);
  EXPECT_EQ(h.percentile(1.0), 10.0);
  rig::TimingStats stats;  // the loops' latency, in whole microseconds
  stats.record(1'500, 0, 1'000'000);
  stats.record(2'999, 0, 1'000'000);
  EXPECT_EQ(stats.latency_percentile_us(0.5), 2.0);
  EXPECT_EQ(stats.latency_percentile_us(1.0), 3.0);
}

TEST(TimingStats, UntimedCyclesCountButLeaveTheExecutionFiguresToTheTimedOnes) {
  rig::TimingStats stats;
  for (int k = 0; k < 32; ++k) {
    if (k % 16 == 0) {
      stats.record(0, 2000, 1'000'000);
    } else {
      stats.record_untimed(0, 1'000'000);
    }
  }
  EXPECT_EQ(stats.cycles(), 32u);
  EXPECT_DOUBLE_EQ(stats.exec_mean_us(), 2.0);  // not 2 us spread over 32 cycles
  EXPECT_DOUBLE_EQ(stats.exec_max_us(), 2.0);
  stats.record_untimed(2'500'000, 1'000'000);  // a wake-up 2.5 ms late is a stall, timed or not
  EXPECT_EQ(stats.stalls(), 1u);
  EXPECT_DOUBLE_EQ(stats.latency_max_us(), 2500.0);
}
