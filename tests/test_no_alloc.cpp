// The loop bodies allocate nothing: operator new is counted on the calling thread while the
// real-time calls run (plant step, control law in every mode, ADC sample, DAC, ring and channel
// operations, the virtual wire, the recorder, the timing statistics, and full cycles of both
// processes' loops over a real wire). Other threads (the recorders' writers) may allocate.
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <unistd.h>

#include <filesystem>
#include <stdexcept>

#include "controller/control_law.hpp"
#include "controller/law_library.hpp"
#include "controller_process/controller_loop.hpp"
#include "daq/adc_model.hpp"
#include "plant_process/plant_loop.hpp"
#include "plant_sim/plant_simulator.hpp"
#include "shm/sampled_signal.hpp"
#include "shm/spsc_ring.hpp"
#include "tools/allocation_counter.hpp"

using namespace hil;
using hil::tools::allocations_in;

TEST(NoAllocation, PlantStep) {
  auto sim = *plant::PlantSimulator::create(plant::CylinderSettings{}, {}, plant::LoadProfile{},
                                            {{0.5, "bulk_modulus_pa", 0.8}}, 1e-3, 2);
  EXPECT_EQ(allocations_in([&] {
              for (int k = 0; k < 1000; ++k) sim.step(5.0);
            }),
            0);
}

namespace {

// The settings of every law the rig has: the four built-in ones and the libraries in its laws
// folder, and the test laws that keep (faulty_none) and break (faulty_allocates) the contract.
control::ControlSettings law_settings(control::ControlMode mode) {
  control::ControlSettings s;
  s.mode = mode;
  s.identification.theta_initial = kTable2SetValues;
  s.identification.trusted_min_samples = 100;
  s.identification.trusted_condition = 1e300;
  s.reference.kind = control::SignalKind::kChirp;
  s.reference.amplitude = 0.01;
  s.excitation.kind = control::SignalKind::kMultiSine;
  s.excitation.tone_count = 1;
  s.excitation.tones[0] = {10.0, 1.0, 0.0};
  return s;
}
control::ControlSettings library_law(const std::string& name, const std::string& path) {
  control::ControlSettings s = law_settings(control::ControlMode::kExternal);
  auto d = control::load_law(name, path);
  EXPECT_TRUE(d) << d.error().message;
  if (!d) return s;
  s.law = *d;
  s.law_name = name;
  for (std::size_t i = 0; i < s.law->keys.size(); ++i)
    s.law_values[control::slot_of(control::ControlMode::kExternal)][i] = s.law->keys[i].initial;
  return s;
}
const std::filesystem::path kLibDir = std::filesystem::path(HIL_BIN_DIR).parent_path() / "lib";

// Allocations in 2000 periods of the law behind ControlLaw (a sensor fault every 100th).
long law_allocations(const control::ControlSettings& s) {
  auto law = *control::ControlLaw::create(s);
  return allocations_in([&] {
    for (int k = 0; k < 2000; ++k) {
      const double t = k * 1e-3;
      auto out = law.update(
          t, {0.001 * std::sin(t), 0.0, 1e6, 1e-6, 1000.0},
          k % 100 != 50 ? control::SensorVerdict::healthy()
                        : control::SensorVerdict{control::SensorFault::kNotANumber, false, false});
      law.finish(out);
    }
  });
}

}  // namespace

TEST(NoAllocation, EveryLaw) {
  for (auto mode : {control::ControlMode::kIdentify, control::ControlMode::kPid,
                    control::ControlMode::kBackstepping, control::ControlMode::kAdaptive}) {
    EXPECT_EQ(law_allocations(law_settings(mode)), 0) << control::control_mode_name(mode);
  }
  for (const char* name : {"sliding_mode", "adrc"}) {
    EXPECT_EQ(law_allocations(library_law(
                  name, (kLibDir / "ehs_hil/laws" / (std::string("lib") + name + ".so")).string())),
              0)
        << name;
  }
  EXPECT_EQ(
      law_allocations(library_law("faulty", (kLibDir / "test_laws/libfaulty_none.so").string())),
      0);
}

TEST(NoAllocation, TheHarnessCatchesALawThatAllocates) {
  // The test law keeps a history from 1 s on: a vector that grows, so allocates now and then.
  EXPECT_GT(law_allocations(
                library_law("faulty", (kLibDir / "test_laws/libfaulty_allocates.so").string())),
            0);
}

TEST(NoAllocation, WireModelsAndChannels) {
  daq::ChannelSettings c;
  c.name = "x";
  c.faults.drop_probability = 0.1;
  c.faults.spike_probability = 0.1;
  c.faults.spike_lsb = 10;
  c.delay_samples = 3;
  daq::AdcModel adc(c, 1);
  const daq::ChannelScale scale(c);
  using Ring = shm::SpscRingStorage<double, 64, shm::FullPolicy::kOverwriteOldest>;
  auto ring = std::make_unique<Ring>();
  shm::RingWriter<Ring> w(ring.get());
  shm::RingReader<Ring> r(ring.get());
  auto sig = std::make_unique<shm::SampledSignalStorage<double, 4>>();
  shm::SampledSignalWriter<double, 4> sw(sig.get());
  shm::SampledSignalReader<double, 4> sr(sig.get());
  EXPECT_EQ(allocations_in([&] {
              shm::Stamped<double> f;
              double v = 0.0;
              for (int k = 0; k < 1000; ++k) {
                adc.sample(daq::dac_output(scale, 0.5), true, k * 1e-3);
                (void)w.try_push(k);
                (void)r.try_pop(f);
                sw.write(k);
                sr.read(v);
              }
            }),
            0);
}

TEST(NoAllocation, TheCounterCounts) {
  // The check above is only worth something if an allocation would be seen.
  EXPECT_GT(allocations_in([] {
              int* p = new int(3);
              asm volatile("" : : "r"(p) : "memory");  // keep the allocation from being elided
              delete p;
            }),
            0);
}

namespace {

// A plant and a controller process's loops in this one process, over a real wire segment.
struct BothLoops {
  explicit BothLoops(const std::string& tag) {
    dir =
        std::filesystem::temp_directory_path() / ("hil_noalloc_" + tag + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    auto cfg =
        rig::load_experiment(std::string(HIL_SOURCE_DIR) + "/config/experiments/adaptive.toml",
                             {"rig.instance=\"noalloc-" + tag + std::to_string(getpid()) + "\""});
    // A constructor cannot ASSERT; an exception fails the test before *cfg is read.
    if (!cfg) throw std::runtime_error("adaptive.toml: " + cfg.error().message);
    auto log =
        std::make_shared<spdlog::logger>("t", std::make_shared<spdlog::sinks::null_sink_mt>());
    ctx = rig::ProcessContext{*cfg, dir.string(), log};
    sim.emplace(*plant::PlantSimulator::create(ctx.cfg.plant.params, ctx.cfg.plant.limits,
                                               ctx.cfg.plant.load, {}, ctx.cfg.period_s, 1));
    law.emplace(*control::ControlLaw::create(ctx.cfg.control));
    plant_io = std::move(*rig::open_side_io(ctx.cfg, shm::Side::kPlant));
    ctrl_io = std::move(*rig::open_side_io(ctx.cfg, shm::Side::kController));
    plant_rec = std::move(*rig::Recorder<plant::PlantRecord>::open(
        (dir / "plant.csv").string(), plant::PlantFieldList::header(), plant::PlantFieldList::csv,
        log));
    ctrl_rec = std::move(*rig::Recorder<control::ControllerRecord>::open(
        (dir / "controller.csv").string(), control::ControllerFieldList::header(),
        control::ControllerFieldList::csv, log));
    plant_loop = std::make_unique<plant::PlantLoop>(ctx, *sim, plant_io, *plant_rec);
    ctrl_loop = std::make_unique<control::ControllerLoop>(
        control::ControllerLoopSettings::of(ctx.cfg), *law, ctrl_io, *ctrl_rec);
  }
  ~BothLoops() {
    ctrl_loop.reset();
    plant_loop.reset();
    plant_rec->stop();
    ctrl_rec->stop();
    std::filesystem::remove_all(dir);
  }
  // One period of each process, the controller half a period after the plant.
  void period(std::uint64_t k) {
    const std::int64_t now = monotonic_ns();
    plant_loop->cycle(k, now, now);
    ctrl_loop->cycle(static_cast<double>(k) * 1e-3, now, monotonic_ns());
  }
  std::filesystem::path dir;
  rig::ProcessContext ctx;
  std::optional<plant::PlantSimulator> sim;
  std::optional<control::ControlLaw> law;
  rig::SideIo plant_io, ctrl_io;
  std::unique_ptr<rig::Recorder<plant::PlantRecord>> plant_rec;
  std::unique_ptr<rig::Recorder<control::ControllerRecord>> ctrl_rec;
  std::unique_ptr<plant::PlantLoop> plant_loop;
  std::unique_ptr<control::ControllerLoop> ctrl_loop;
};

}  // namespace

TEST(NoAllocation, FullCyclesOfBothLoops) {
  BothLoops rig_loops("cycles");
  for (std::uint64_t k = 0; k < 10; ++k) rig_loops.period(k);  // first use of everything
  EXPECT_EQ(allocations_in([&] {
              for (std::uint64_t k = 10; k < 3000; ++k) rig_loops.period(k);
            }),
            0);
  // The cycles ran for real: the controller identified and the plant moved.
  EXPECT_GT(rig_loops.law->identifier().updates(), 0);
  EXPECT_NE(rig_loops.sim->state()[0], 0.0);
}

TEST(NoAllocation, LiveChangesAtASampleBoundary) {
  BothLoops rig_loops("live");
  for (std::uint64_t k = 0; k < 10; ++k) rig_loops.period(k);
  // Validated and posted off the loop (the console thread's part), applied by the loops.
  auto live = rig::LiveConfig::from(rig_loops.ctx.cfg);
  ASSERT_TRUE(live) << live.error().message;
  for (const char* set : {"wire.noise_lsb=20", "controller.pid.kp=2500",
                          "wire.sensors.position.faults={spike_probability=0.5, spike_lsb=100.0}",
                          "load.base_n=1500"}) {
    auto s = live->check(set);
    ASSERT_TRUE(s) << s.error().message;
    live->commit(set);
    ASSERT_GT(rig_loops.ctrl_loop->inbox().post(set, *s), 0u);
    ASSERT_GT(rig_loops.plant_loop->inbox().post(set, *s), 0u);
  }
  EXPECT_EQ(allocations_in([&] {
              for (std::uint64_t k = 10; k < 1000; ++k) rig_loops.period(k);
            }),
            0);
  EXPECT_EQ(rig_loops.ctrl_loop->inbox().applied_count(), 4u);
  EXPECT_EQ(rig_loops.plant_loop->inbox().applied_count(), 4u);
  EXPECT_DOUBLE_EQ(rig_loops.ctrl_loop->inbox().applied_at(4), 10e-3);  // the next sample
  // The ADC took the spikes (the wire counts them), the plant the load.
  EXPECT_GT(rig_loops.ctrl_io.io->counters().spikes[0], 100u);
  EXPECT_NEAR(rig_loops.sim->load_force_n(), 1500.0, 1e-9);
}

TEST(NoAllocation, WireRecorderAndTiming) {
  BothLoops rig_loops("parts");
  daq::InputFrame in;
  std::array<double, daq::kMaxChannels> out{};
  rig::TimingStats stats;
  plant::PlantRecord prec{};
  (void)rig_loops.plant_io.io->write_outputs(out, false, monotonic_ns());
  EXPECT_EQ(allocations_in([&] {
              for (int k = 0; k < 1000; ++k) {
                out[0] = 1e-3 * k;
                const std::int64_t now = monotonic_ns();
                (void)rig_loops.plant_io.io->write_outputs(out, k % 2 == 0, now);
                (void)rig_loops.ctrl_io.io->read_inputs(in, k * 1e-3, now);
                (void)rig_loops.ctrl_io.io->write_outputs(out, k % 2 == 0, now);
                (void)rig_loops.plant_io.io->read_inputs(in, k * 1e-3, now);
                rig_loops.plant_rec->try_push(prec);
                rig_loops.plant_rec->event(rig::make_event(rig::Event::kInfo, 0.0, "x", 1.0));
                stats.record(k * 1000, 2000, 1'000'000);
              }
            }),
            0);
  EXPECT_EQ(stats.cycles(), 1000u);
}
