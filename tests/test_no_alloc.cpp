// The loop bodies allocate nothing: global operator new is counted while the real-time calls
// run (plant step, control law in every mode, ADC sample, DAC, ring and channel operations).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "controller/control_law.hpp"
#include "daq/adc_model.hpp"
#include "plant_sim/plant_simulator.hpp"
#include "shm/sampled_signal.hpp"
#include "shm/spsc_ring.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

// Every replaceable allocation function, so that new and delete always pair up.
namespace {
void* counted(std::size_t n, std::size_t align = 0) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (n == 0) n = 1;
  if (align == 0) return std::malloc(n);
  return std::aligned_alloc(align, (n + align - 1) / align * align);
}
}  // namespace
void* operator new(std::size_t n) {
  if (void* p = counted(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  if (void* p = counted(n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return counted(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return counted(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  if (void* p = counted(n, static_cast<std::size_t>(a))) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) {
  if (void* p = counted(n, static_cast<std::size_t>(a))) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

using namespace hil;

namespace {

// Counts allocations made by fn.
template <typename F>
long allocations_in(F&& fn) {
  g_allocations = 0;
  g_counting = true;
  fn();
  g_counting = false;
  return g_allocations.load();
}

}  // namespace

TEST(NoAllocation, PlantStep) {
  auto sim = *plant::PlantSimulator::create(plant::CylinderParams{}, {}, plant::LoadProfile{},
                                            {{0.5, "bulk_modulus_pa", 0.8}}, 1e-3, 2);
  EXPECT_EQ(allocations_in([&] {
              for (int k = 0; k < 1000; ++k) sim.step(5.0);
            }),
            0);
}

TEST(NoAllocation, ControlLawInEveryMode) {
  for (auto mode : {control::ControlMode::kIdentify, control::ControlMode::kPid,
                    control::ControlMode::kBackstepping, control::ControlMode::kAdaptive}) {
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
    auto law = *control::ControlLaw::create(s);
    EXPECT_EQ(allocations_in([&] {
                for (int k = 0; k < 1000; ++k) {
                  const double t = k * 1e-3;
                  law.update(t, {0.001 * std::sin(t), 0.0, 1e6, 1e-6, 1000.0},
                             k % 100 != 50 ? control::SensorVerdict::healthy()
                                           : control::SensorVerdict{control::SensorFault::kNotANumber,
                                                                    false, false});
                }
              }),
              0)
        << control::control_mode_name(mode);
  }
}

TEST(NoAllocation, WireModelsAndChannels) {
  daq::ChannelConfig c;
  c.name = "x";
  c.faults.drop_probability = 0.1;
  c.faults.spike_probability = 0.1;
  c.faults.spike_lsb = 10;
  c.delay_samples = 3;
  daq::AdcModel adc(c, 1);
  const daq::ChannelScale scale(c);
  auto ring = std::make_unique<shm::SpscRingStorage<double, 64>>();
  shm::RingWriter<double, 64> w(ring.get(), shm::FullPolicy::kOverwriteOldest);
  shm::RingReader<double, 64> r(ring.get());
  auto sig = std::make_unique<shm::SampledSignalStorage<double, 4>>();
  shm::SampledSignalWriter<double, 4> sw(sig.get());
  shm::SampledSignalReader<double, 4> sr(sig.get());
  EXPECT_EQ(allocations_in([&] {
              shm::Stamped<double> f;
              double v = 0.0;
              for (int k = 0; k < 1000; ++k) {
                adc.sample(daq::dac_output(scale, 0.5), true, k * 1e-3);
                w.try_push(k);
                r.try_pop(f);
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
