// hil::daq: the 16-bit ADC/DAC model, fault injection counts, the virtual wire's zero-order
// hold and staleness across two real processes, and the comedi conversions through comedilib.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "core/clock.hpp"
#include "daq/adc_model.hpp"
#include "daq/comedi_backend.hpp"
#include "daq/heartbeat.hpp"
#if HIL_HAVE_COMEDI
#include "daq/comedi_io.hpp"
#endif
#include "daq/dds/playout_clock.hpp"
#include "daq/virtual_wire.hpp"

using namespace hil;
using namespace hil::daq;

namespace {

ChannelSettings channel(double noise_lsb, double span = 10.0) {
  ChannelSettings c;
  c.name = "test";
  c.unit = "V";
  c.eng_min = -span;
  c.eng_max = span;
  c.noise_lsb = noise_lsb;
  return c;
}

// Statistics of (code error) at many input levels, in LSB.
struct Stats {
  double mean = 0.0, rms = 0.0;
};
Stats code_error(double noise_lsb, std::uint64_t seed) {
  AdcModel adc(channel(noise_lsb), seed);
  const ChannelScale s(channel(noise_lsb));
  double sum = 0.0, sum2 = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double v = -9.0 + 18.0 * (i % 1000) / 1000.0 + 1e-4 * i / n;  // spread over codes
    const auto smp = adc.sample(v, true, 0.0);
    const double err = (s.from_code(smp.code) - v) / s.lsb_phys();
    sum += err;
    sum2 += err * err;
  }
  return {sum / n, std::sqrt(sum2 / n)};
}

}  // namespace

TEST(AdcModel, QuantizationMeanErrorBelowHalfLsb) {
  const Stats s = code_error(0.0, 1);
  EXPECT_LT(std::abs(s.mean), 0.5);
  EXPECT_NEAR(s.rms, std::sqrt(1.0 / 12.0), 0.02);  // uniform quantization error
}

TEST(AdcModel, NoiseRmsEqualsTheConfiguredValue) {
  for (double sigma : {1.0, 3.0}) {
    const Stats s = code_error(sigma, 2);
    // Measured rms = sqrt(sigma^2 + 1/12): the noise plus the quantization of it.
    const double noise = std::sqrt(std::max(0.0, s.rms * s.rms - 1.0 / 12.0));
    EXPECT_NEAR(noise / sigma, 1.0, 0.05) << sigma;
    EXPECT_LT(std::abs(s.mean), 0.5);
  }
}

TEST(AdcModel, EndCodesClampAndFlag) {
  AdcModel adc(channel(0.0), 3);
  auto hi = adc.sample(12.0, true, 0.0);
  EXPECT_EQ(hi.code, kMaxData16);
  EXPECT_TRUE(hi.flags & kSaturated);
  EXPECT_NEAR(hi.value, 10.0, 1e-9);
  auto lo = adc.sample(-50.0, true, 0.0);
  EXPECT_EQ(lo.code, 0u);
  EXPECT_TRUE(lo.flags & kSaturated);
  auto mid = adc.sample(0.0, true, 0.0);
  EXPECT_FALSE(mid.flags & kSaturated);
  EXPECT_EQ(adc.counts().saturated, 2u);
}

TEST(AdcModel, SameSeedSameCodesOtherSeedOtherCodes) {
  AdcModel a(channel(1.0), 42), b(channel(1.0), 42), c(channel(1.0), 43);
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const double v = std::sin(i * 0.01);
    const auto ca = a.sample(v, true, 0.0).code, cb = b.sample(v, true, 0.0).code;
    ASSERT_EQ(ca, cb);
    differ += ca != c.sample(v, true, 0.0).code;
  }
  EXPECT_GT(differ, 100);
}

TEST(AdcModel, DacHoldsTheQuantizedValue) {
  const ChannelScale s(channel(0.0, 0.25));
  const double held = dac_output(s, 0.1234567);
  EXPECT_NEAR(held, s.to_physical(0.1234567), s.lsb_phys() / 2 + 1e-12);
  EXPECT_DOUBLE_EQ(s.from_code(s.to_code(held)), held);  // a code value round-trips exactly
}

TEST(Faults, CountsMatchWhatTheSamplesShow) {
  ChannelSettings c = channel(1.0);
  c.faults.drop_probability = 0.05;
  c.faults.spike_probability = 0.01;
  c.faults.spike_lsb = 500;
  AdcModel adc(c, 9);
  const int n = 100000;
  std::uint64_t dropped_seen = 0;
  for (int i = 0; i < n; ++i) {
    const auto s = adc.sample(std::sin(i * 1e-3), true, i * 1e-3);
    dropped_seen += (s.flags & kDropped) != 0;
  }
  EXPECT_EQ(adc.counts().dropped, dropped_seen);
  const double p = static_cast<double>(dropped_seen) / (n - 1);
  EXPECT_NEAR(p, 0.05, 4 * std::sqrt(0.05 * 0.95 / n));
  EXPECT_NEAR(static_cast<double>(adc.counts().spikes) / n, 0.01, 4 * std::sqrt(0.01 / n));
}

TEST(Faults, ScheduledFaultsCountExactly) {
  ChannelSettings c = channel(1.0);
  c.faults.freeze_from_s = 2.0;
  AdcModel frozen(c, 1);
  std::uint32_t code_at_freeze = 0;
  for (int i = 0; i < 5000; ++i) {
    const auto s = frozen.sample(std::sin(i * 1e-2), true, i * 1e-3);
    if (i == 1999) code_at_freeze = s.code;
    if (i >= 2000) {
      ASSERT_EQ(s.code, code_at_freeze);
    }
  }
  EXPECT_EQ(frozen.counts().frozen, 3000u);
  ChannelSettings n = channel(1.0);
  n.faults.nan_from_s = 1.0;
  n.faults.offset = 0.5;
  AdcModel nan_adc(n, 1);
  int nans = 0;
  for (int i = 0; i < 3000; ++i) nans += std::isnan(nan_adc.sample(0.0, true, i * 1e-3).value);
  EXPECT_EQ(nans, 2000);
  EXPECT_EQ(nan_adc.counts().nans, 2000u);
  ChannelSettings o = channel(0.0);
  o.faults.offset = 0.5;
  o.faults.drift_per_s = 0.1;
  AdcModel off(o, 1);
  EXPECT_NEAR(off.sample(1.0, true, 10.0).value, 2.5, 2 * ChannelScale(o).lsb_eng());
  EXPECT_EQ(off.counts().offset, 1u);
  EXPECT_EQ(frozen.counts().offset, 0u);
}

TEST(Faults, TransportDelayInSamples) {
  ChannelSettings c = channel(0.0);
  c.delay_samples = 3;
  AdcModel adc(c, 1);
  std::vector<double> got;
  for (int i = 0; i < 10; ++i) got.push_back(adc.sample(i * 1.0, true, 0).value);
  EXPECT_NEAR(got[9], 6.0, 1e-3);
  EXPECT_NEAR(got[2], 0.0, 1e-3);
}

TEST(VirtualWire, ZeroOrderHoldAndStalenessAcrossTwoProcesses) {
  const std::string name = "ehs-hil-test-" + std::to_string(getpid()) + "-wire";
  ChannelSettings sensor = channel(0.0);
  sensor.name = "position";
  ChannelSettings valve = channel(0.0);
  valve.name = "valve_current";
  auto plant = VirtualWire::create(name, shm::Side::kPlant, {valve}, {sensor}, 1);
  ASSERT_TRUE(plant.has_value()) << plant.error().message;
  int pipefd[2];
  ASSERT_EQ(pipe(pipefd), 0);
  const pid_t child = fork();
  if (child == 0) {
    // Controller side: samples every 1 ms while the plant writes every 10 ms.
    close(pipefd[0]);
    auto ctl = VirtualWire::open(name, shm::Side::kController, {sensor}, {valve}, 2);
    if (!ctl) _exit(3);
    std::uint64_t fresh = 0, stale = 0, held_ok = 1, reads = 0, first_seq = 0, last_seq = 0;
    std::uint64_t long_gaps = 0;  // reads more than a writer's period after the one before
    double last = NAN, max_age_ms = 0, max_gap_ms = 0;
    std::int64_t prev_ns = 0;
    InputFrame in;
    for (int i = 0; i < 400; ++i) {
      const std::int64_t now = monotonic_ns();
      if ((*ctl)->read_inputs(in, i * 1e-3, now) == IoStatus::kOk) {
        if (reads > 0) {
          const double gap_ms = static_cast<double>(now - prev_ns) / 1e6;
          max_gap_ms = std::max(max_gap_ms, gap_ms);
          if (gap_ms > 10.0) ++long_gaps;
        }
        prev_ns = now;
        const bool first = reads++ == 0;
        if (first) first_seq = in.seq;
        last_seq = in.seq;
        if (in.fresh) {
          if (!first) ++fresh;  // an update after the first read's
        } else {
          ++stale;
          if (in.value[0] != last) held_ok = 0;  // a stale read must repeat the held value
        }
        last = in.value[0];
        max_age_ms = std::max(max_age_ms, in.age_ns / 1e6);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    // Updates written between the first read and the last (telemetry of the wire model).
    const double span = static_cast<double>(last_seq - first_seq);
    const double out[8] = {static_cast<double>(fresh),
                           static_cast<double>(stale),
                           static_cast<double>(held_ok),
                           static_cast<double>(reads),
                           max_age_ms,
                           span,
                           static_cast<double>(long_gaps),
                           max_gap_ms};
    if (write(pipefd[1], out, sizeof(out)) != sizeof(out)) _exit(4);
    _exit(0);
  }
  close(pipefd[1]);
  std::array<double, kMaxChannels> v{};
  double max_write_gap_ms = 0;
  std::int64_t prev_write = 0;
  for (int i = 0; i < 60; ++i) {
    v[0] = std::sin(i * 0.3) * 5.0;
    const std::int64_t now = monotonic_ns();
    if (i > 0) max_write_gap_ms = std::max(max_write_gap_ms, (now - prev_write) / 1e6);
    prev_write = now;
    ASSERT_EQ((*plant)->write_outputs(v, false, now), IoStatus::kOk);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  double res[8] = {};
  ASSERT_EQ(read(pipefd[0], res, sizeof(res)), static_cast<ssize_t>(sizeof(res)));
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_GT(res[3], 300);         // reads with data
  EXPECT_EQ(res[2], 1.0);         // stale reads repeated the held value
  EXPECT_GT(res[1], 5 * res[0]);  // ~10 reads per update: mostly stale
  // Every update written while the reader read was seen: its fresh reads are the updates
  // between its first read and its last, less at most one for each read that came more than a
  // writer's period after the one before (a stall can hide an update behind the next).
  std::printf(
      "fresh %.0f of %.0f updates, %.0f read gaps > 10 ms (max %.1f ms), oldest held "
      "sample %.1f ms, longest write gap %.1f ms\n",
      res[0], res[5], res[6], res[7], res[4], max_write_gap_ms);
  EXPECT_GT(res[5], 20);  // the reader's 400 ms saw about 40 updates
  EXPECT_LE(res[5] - res[0], res[6]);
  EXPECT_LE(res[0], res[5]);
  // A held sample ages towards the writer's period, and never beyond the longest time between
  // two writes plus the read's own gap (measured 10.1 ms; bound the measured gaps + 1 ms).
  EXPECT_GT(res[4], 5.0);
  EXPECT_LT(res[4], max_write_gap_ms + res[7] + 1.0);
}

TEST(VirtualWire, CorruptChannelCountIsAnError) {
  const std::string name = "ehs-hil-test-" + std::to_string(getpid()) + "-wire2";
  ChannelSettings c = channel(0.0);
  auto plant = VirtualWire::create(name, shm::Side::kPlant, {c}, {c}, 1);
  ASSERT_TRUE(plant.has_value());
  auto ctl = VirtualWire::open(name, shm::Side::kController, {c, c}, {c}, 1);  // expects 2 inputs
  ASSERT_TRUE(ctl.has_value());
  std::array<double, kMaxChannels> v{};
  ASSERT_EQ((*plant)->write_outputs(v, false, monotonic_ns()), IoStatus::kOk);
  InputFrame in;
  EXPECT_EQ((*ctl)->read_inputs(in, 0, monotonic_ns()), IoStatus::kError);
  EXPECT_EQ((*ctl)->counters().errors, 1u);
}

TEST(VirtualWire, DelayedHeartbeatLineComesWithTheSampleDelay) {
  const std::string name = "ehs-hil-test-" + std::to_string(getpid()) + "-wire3";
  ChannelSettings c = channel(0.0);
  auto plant = VirtualWire::create(name, shm::Side::kPlant, {c}, {c}, 1);
  ASSERT_TRUE(plant.has_value());
  const std::int64_t delay_ns = 50'000'000;  // 50 ms: far beyond this machine's stalls
  WireOptions delayed;
  delayed.input_delay_ns = delay_ns;
  delayed.heartbeat_delayed = true;
  auto ctl = VirtualWire::open(name, shm::Side::kController, {c}, {c}, 1, delayed);
  ASSERT_TRUE(ctl.has_value());
  std::array<double, kMaxChannels> v{};
  const std::int64_t t0 = monotonic_ns();
  bool level = true;
  // A frame stamped now: neither its samples nor its heartbeat level before the delay.
  ASSERT_EQ((*plant)->write_outputs(v, false, t0), IoStatus::kOk);
  EXPECT_EQ((*ctl)->read_heartbeat(level), IoStatus::kNoData);
  // One stamped a delay ago is through: its level (false).
  ASSERT_EQ((*plant)->write_outputs(v, false, t0 - delay_ns), IoStatus::kOk);
  ASSERT_EQ((*ctl)->read_heartbeat(level), IoStatus::kOk);
  EXPECT_FALSE(level);
  // A newer frame with the line high, stamped now: the level stays low until the delay passes.
  ASSERT_EQ((*plant)->write_outputs(v, true, monotonic_ns()), IoStatus::kOk);
  ASSERT_EQ((*ctl)->read_heartbeat(level), IoStatus::kOk);
  EXPECT_FALSE(level);
  std::this_thread::sleep_for(std::chrono::nanoseconds(delay_ns + 5'000'000));
  ASSERT_EQ((*ctl)->read_heartbeat(level), IoStatus::kOk);
  EXPECT_TRUE(level);
  // Without the delayed line (the virtual wire's default) the level is the newest frame's.
  WireOptions samples_only;
  samples_only.input_delay_ns = delay_ns;
  auto ctl2 = VirtualWire::open(name, shm::Side::kController, {c}, {c}, 1, samples_only);
  ASSERT_TRUE(ctl2.has_value());
  ASSERT_EQ((*plant)->write_outputs(v, false, monotonic_ns()), IoStatus::kOk);
  ASSERT_EQ((*ctl2)->read_heartbeat(level), IoStatus::kOk);
  EXPECT_FALSE(level);
}

TEST(PlayoutClock, SynchronizedClocksStampTheSourceInstantAndCountLateSamples) {
  PlayoutClock clock(true, 200'000);
  auto v = clock.accept(1'000'000, 1'060'000);  // 60 us in transit
  EXPECT_TRUE(v.take);
  EXPECT_FALSE(v.late);
  EXPECT_EQ(v.stamp_ns, 1'000'000);
  v = clock.accept(2'000'000, 2'250'000);  // 250 us: after its playout instant
  EXPECT_TRUE(v.take);
  EXPECT_TRUE(v.late);
  EXPECT_EQ(v.stamp_ns, 2'000'000);
  v = clock.accept(1'500'000, 2'260'000);  // older than one already played: reordered
  EXPECT_FALSE(v.take);
  v = clock.accept(3'000'000, 3'200'000);  // exactly at its playout instant: in time
  EXPECT_TRUE(v.take);
  EXPECT_FALSE(v.late);
}

TEST(PlayoutClock, IndependentClocksFollowTheFastestTransitAndItsDrift) {
  // The sender's clock is 5 s behind ours and runs 100 ppm slow; transits 40-90 us.
  PlayoutClock clock(false, 200'000, 100);
  const std::int64_t offset = 5'000'000'000;
  std::int64_t worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const std::int64_t ours = static_cast<std::int64_t>(k) * 1'000'000;
    const std::int64_t source = ours - offset - ours / 10'000;  // 100 ppm
    const std::int64_t transit = 40'000 + (k * 37 % 50) * 1'000;
    const auto v = clock.accept(source, ours + transit);
    ASSERT_TRUE(v.take);
    EXPECT_FALSE(v.late) << k;
    // Its stamp on our clock: the source instant plus the fastest transit, which the drift
    // moves by 0.1 us a sample while the minimum is up to two windows (200 samples) old.
    if (k >= 200) worst = std::max(worst, std::abs(v.stamp_ns - (ours + 40'000)));
  }
  EXPECT_LE(worst, 20'000);  // measured 19.8 us: two windows of drift, as computed
  EXPECT_GE(worst, 5'000);   // and the drift is there: the estimate is not the true offset
}

#if HIL_HAVE_COMEDI
TEST(Comedi, ConversionsAgreeWithTheAdcModel) {
  comedi_range r{-10.0, 10.0, UNIT_volt};
  const lsampl_t maxdata = 65535;
  const ChannelScale s(channel(0.0));
  comedi_set_global_oor_behavior(COMEDI_OOR_NUMBER);
  for (lsampl_t code : {1u, 100u, 32767u, 32768u, 40000u, 65534u}) {
    EXPECT_NEAR(comedi_code_to_physical(code, r, maxdata), s.from_code(code), 1e-9) << code;
  }
  for (double v : {-9.99, -1.0, 0.0, 0.123, 7.5, 9.99}) {
    const auto ours = static_cast<long>(s.to_code(v));
    const auto theirs = static_cast<long>(comedi_physical_to_code(v, r, maxdata));
    EXPECT_LE(std::abs(ours - theirs), 1) << v;
  }
  // Out of range codes convert to NaN, which the controller treats as a failed sensor.
  comedi_set_global_oor_behavior(COMEDI_OOR_NAN);
  EXPECT_TRUE(std::isnan(comedi_code_to_physical(0, r, maxdata)));
  EXPECT_TRUE(std::isnan(comedi_code_to_physical(maxdata, r, maxdata)));
  EXPECT_EQ(comedi_physical_to_code(NAN, r, maxdata), 0u);
  EXPECT_EQ(comedi_physical_to_code(100.0, r, maxdata), maxdata);
  // 4-20 mA.
  comedi_range ma{4.0, 20.0, UNIT_mA};
  EXPECT_NEAR(comedi_code_to_physical(32768, ma, maxdata), 12.0, 1e-3);
}

TEST(Comedi, OpenFailureNamesTheDevice) {
  auto io = ComediIo::open("/dev/comedi-does-not-exist", {channel(0.0)}, {}, {}, {-1, 1});
  ASSERT_FALSE(io);
  EXPECT_NE(io.error().message.find("/dev/comedi-does-not-exist"), std::string::npos)
      << io.error().message;
}

TEST(Comedi, HardwareOpensAndReadsOneInput) {
  if (!std::filesystem::exists("/dev/comedi0")) {
    GTEST_SKIP() << "no /dev/comedi0 on this machine: the DAQ card path is not exercised";
  }
  ChannelSettings in = channel(0.0);
  auto io = ComediIo::open("/dev/comedi0", {in}, {}, {}, {-1, 1});
  ASSERT_TRUE(io.has_value()) << io.error().message;
  InputFrame f;
  EXPECT_EQ((*io)->read_inputs(f, 0.0, monotonic_ns()), IoStatus::kOk);
}

// With a loopback cable from analog output 0 to analog input 0 of /dev/comedi0 (and
// HIL_COMEDI_LOOPBACK=1 to say so), a sweep written to the output is read back on the input.
TEST(Comedi, HardwareLoopbackRoundTrip) {
  if (!std::filesystem::exists("/dev/comedi0") || std::getenv("HIL_COMEDI_LOOPBACK") == nullptr) {
    GTEST_SKIP() << "needs /dev/comedi0 with AO0 wired to AI0 and HIL_COMEDI_LOOPBACK=1";
  }
  const ChannelSettings c = channel(0.0);
  auto io = ComediIo::open("/dev/comedi0", {c}, {c}, {}, {-1, 1});
  ASSERT_TRUE(io.has_value()) << io.error().message;
  for (double v = -8.0; v <= 8.0; v += 2.0) {
    std::array<double, kMaxChannels> out{};
    out[0] = v;
    ASSERT_EQ((*io)->write_outputs(out, false, monotonic_ns()), IoStatus::kOk);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // settling of the output stage
    InputFrame f;
    ASSERT_EQ((*io)->read_inputs(f, 0.0, monotonic_ns()), IoStatus::kOk);
    // A card's gain and offset errors are typically below 0.1 % of the span; 1 % allowed.
    EXPECT_NEAR(f.value[0], v, 0.2) << "written " << v << " V";
  }
}
#else
TEST(Comedi, WithoutComedilibACardIsRefusedNamingThePackage) {
  auto io = open_comedi("/dev/comedi0", {channel(0.0)}, {}, {}, {-1, 1});
  ASSERT_FALSE(io.has_value());
  EXPECT_NE(io.error().message.find("libcomedi-dev"), std::string::npos) << io.error().message;
}
#endif

TEST(Heartbeat, MonitorTimesTheLineOnItsOwnClock) {
  HeartbeatMonitor hb;
  EXPECT_GT(hb.silent_ns(0), 1'000'000'000'000LL);  // never watched: silent forever
  EXPECT_FALSE(hb.sample(false, 1'000));            // first sample: silence counts from here
  EXPECT_EQ(hb.silent_ns(21'000), 20'000);
  EXPECT_FALSE(hb.sample(false, 2'000));  // no edge
  EXPECT_TRUE(hb.sample(true, 3'000));    // an edge
  EXPECT_EQ(hb.toggles(), 1u);
  EXPECT_EQ(hb.silent_ns(5'000), 2'000);
  EXPECT_FALSE(hb.sample(true, 4'000));
  EXPECT_TRUE(hb.sample(false, 5'000));
  EXPECT_EQ(hb.toggles(), 2u);
  hb.reset();
  EXPECT_EQ(hb.toggles(), 0u);
}

TEST(Heartbeat, CrossesTheVirtualWireBesideTheAnalogChannels) {
  const std::string name = "ehs-hil-test-" + std::to_string(getpid()) + "-beat";
  const ChannelSettings c = channel(0.0);
  auto plant = VirtualWire::create(name, shm::Side::kPlant, {c}, {c}, 1);
  ASSERT_TRUE(plant.has_value()) << plant.error().message;
  auto ctl = VirtualWire::open(name, shm::Side::kController, {c}, {c}, 1);
  ASSERT_TRUE(ctl.has_value()) << ctl.error().message;
  std::array<double, kMaxChannels> v{};
  for (bool level : {true, false, true}) {
    v[0] = level ? 2.0 : -2.0;
    ASSERT_EQ((*plant)->write_outputs(v, level, monotonic_ns()), IoStatus::kOk);
    InputFrame in;
    ASSERT_EQ((*ctl)->read_inputs(in, 0.0, monotonic_ns()), IoStatus::kOk);
    EXPECT_EQ(in.heartbeat, level);
    EXPECT_NEAR(in.value[0], v[0], 1e-3);
    ASSERT_EQ((*ctl)->write_outputs(v, !level, monotonic_ns()), IoStatus::kOk);
    ASSERT_EQ((*plant)->read_inputs(in, 0.0, monotonic_ns()), IoStatus::kOk);
    EXPECT_EQ(in.heartbeat, !level);
  }
}

// The ADC's noise: standard normal in its moments and its tail (the ziggurat's wedges and the
// exact tail beyond its base layer), the same stream for the same seed.
TEST(ZigguratNormal, MomentsTailsAndDeterminism) {
  hil::daq::ZigguratNormal z;
  std::mt19937_64 g(42), g2(42);
  const int n = 2'000'000;
  double sum = 0, sum2 = 0, sum4 = 0;
  int beyond1 = 0, beyond3 = 0, beyond3_44 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = z(g);
    ASSERT_EQ(x, z(g2));
    sum += x;
    sum2 += x * x;
    sum4 += x * x * x * x;
    beyond1 += std::abs(x) > 1.0;
    beyond3 += std::abs(x) > 3.0;
    beyond3_44 += std::abs(x) > 3.442619855899;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  // Standard errors at n = 2e6: mean 0.0007, variance 0.001, kurtosis 0.007; bounds 5 sigma.
  EXPECT_NEAR(mean, 0.0, 0.0035);
  EXPECT_NEAR(var, 1.0, 0.005);
  EXPECT_NEAR(sum4 / n, 3.0, 0.035);
  // P(|x| > 1) = 0.3173, > 3 = 0.0027, > 3.4426 (the tail sampler) = 0.000576.
  EXPECT_NEAR(static_cast<double>(beyond1) / n, 0.3173, 0.0017);
  EXPECT_NEAR(static_cast<double>(beyond3) / n, 0.0027, 0.00019);
  EXPECT_NEAR(static_cast<double>(beyond3_44) / n, 0.000576, 0.000085);
}
