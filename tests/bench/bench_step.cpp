// Google Benchmarks of the loop bodies: one RK4 step of the plant model, one controller step
// (identification + backstepping, the adaptive loop's per-period work), one ADC sample, one
// sensor frame through the virtual wire.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "controller/control_law.hpp"
#include "core/clock.hpp"
#include "daq/adc_model.hpp"
#include "daq/virtual_wire.hpp"
#include "plant_fmu/fmu_plant.hpp"
#include "plant_sim/plant_simulator.hpp"

using namespace hil;

static void BM_PlantRk4Step(benchmark::State& state) {
  auto sim = *plant::PlantSimulator::create(plant::CylinderSettings{}, {}, plant::LoadProfile{}, {},
                                            1e-3, static_cast<int>(state.range(0)));
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sim.step(10.0 * std::sin(t)));
    t += 1e-3;
    if (t > 100.0) {  // keep the state bounded over long runs
      sim.set_state(sim.model().equilibrium(1000.0));
      t = 0.0;
    }
  }
}
BENCHMARK(BM_PlantRk4Step)->Arg(1)->Arg(4);

// The same plant through its FMU (ehs_cylinder.fmu): the inputs set, fmi2DoStep, the four
// outputs read, as the plant process does each period (plant.model = "fmu"); range(1) is the
// timing stride (16 in lock-step, 1 in real time: two clock reads a step).
static void BM_FmuPlantStep(benchmark::State& state) {
  plant::FmuPlantSettings s;
  s.path = std::string(HIL_BIN_DIR) + "/../fmus/ehs_cylinder.fmu";
  s.load_force = "load_force_n";
  s.parameters = {{"substeps", static_cast<long long>(state.range(0))}};
  auto p = plant::FmuPlant::create(s, plant::RigPlantSide{});
  if (!p) {
    state.SkipWithError(p.error().message.c_str());
    return;
  }
  (*p)->set_timing_stride(static_cast<std::uint64_t>(state.range(1)));
  double t = 0.0;
  for (auto _ : state) {
    (*p)->advance(10.0 * std::sin(t));
    benchmark::DoNotOptimize((*p)->state());
    t += 1e-3;
  }
}
BENCHMARK(BM_FmuPlantStep)->Args({1, 16})->Args({4, 16})->Args({1, 1})->Args({4, 1});

// A sine and cosine of t advanced by rotation: the harness's inputs without four libm calls a
// step (about 50 ns, a tenth of the step it measures).
class Phasor {
 public:
  Phasor(double rate_rad_per_s, double dt_s)
      : cos_step_(std::cos(rate_rad_per_s * dt_s)), sin_step_(std::sin(rate_rad_per_s * dt_s)) {}
  [[nodiscard]] double sin() const { return s_; }
  [[nodiscard]] double cos() const { return c_; }
  void advance() {
    const double c = c_ * cos_step_ - s_ * sin_step_;
    s_ = s_ * cos_step_ + c_ * sin_step_;
    c_ = c;
  }

 private:
  double cos_step_, sin_step_, c_ = 1.0, s_ = 0.0;
};

// One controller period after another: the law's update, then its learning after the command.
static void run_controller_steps(benchmark::State& state, control::ControlLaw law) {
  double t = 0.0;
  Phasor w1(1.0, 1e-3), w2(2.0, 1e-3), w3(3.0, 1e-3);
  for (auto _ : state) {
    const control::Measurement m{0.01 * w1.sin(), 0.03 * w1.cos(), 2e6 + 1e5 * w3.sin(),
                                 1e-5 * w2.sin(), 1000.0};
    w1.advance();
    w2.advance();
    w3.advance();
    auto out = law.update(t, m, control::SensorVerdict::healthy());
    law.finish(out);
    benchmark::DoNotOptimize(out);
    t += 1e-3;
  }
}

static void BM_ControllerStep(benchmark::State& state) {
  control::ControlSettings s;
  s.mode = control::ControlMode::kAdaptive;
  s.identification.theta_initial = kTable2SetValues;
  s.identification.trusted_min_samples = 0;
  s.identification.trusted_condition = 1e300;  // backstepping from the first sample
  s.reference.kind = control::SignalKind::kMultiSine;
  s.reference.tone_count = 1;
  s.reference.tones[0] = {0.05, 0.5, 0.0};
  run_controller_steps(state, *control::ControlLaw::create(s));
}
BENCHMARK(BM_ControllerStep);

// The identification experiment's controller step: the excitation current, then the
// identifier's learning (filters and the three RLS rows) after the command is out.
static void BM_IdentificationStep(benchmark::State& state) {
  control::ControlSettings s;
  s.mode = control::ControlMode::kIdentify;
  s.identification.theta_initial = kTable2SetValues;
  s.excitation.kind = control::SignalKind::kMultiSine;
  s.excitation.tone_count = 1;
  s.excitation.tones[0] = {10.0, 1.0, 0.0};
  run_controller_steps(state, *control::ControlLaw::create(s));
}
BENCHMARK(BM_IdentificationStep);

static void BM_AdcSample(benchmark::State& state) {
  daq::ChannelSettings c;
  c.name = "position";
  c.eng_min = -0.25;
  c.eng_max = 0.25;
  daq::AdcModel adc(c, 1);
  double v = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(adc.sample(v, true, 0.0));
    v += 1e-6;
  }
}
BENCHMARK(BM_AdcSample);

// One sensor frame of N channels through the virtual wire: the plant's write (DAC model) and
// the controller's read (ADC model with noise), both in this process (the cross-core transfer
// is shm_bench's): the signal table's cost as it grows from the paper's five sensors.
static void BM_WireFrame(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<daq::ChannelSettings> sensors(n);
  for (std::size_t i = 0; i < n; ++i) {
    sensors[i].name = "s" + std::to_string(i);
    sensors[i].channel = static_cast<int>(i);
  }
  daq::ChannelSettings valve;
  valve.name = "valve_current";
  const std::string name = "ehs-hil-bench-" + std::to_string(::getpid()) + "-frame";
  auto plant = daq::VirtualWire::create(name, shm::Side::kPlant, {valve}, sensors, 1);
  auto ctl = daq::VirtualWire::open(name, shm::Side::kController, sensors, {valve}, 2);
  if (!plant || !ctl) {
    state.SkipWithError("the wire's segment cannot be made");
    return;
  }
  std::array<double, daq::kMaxChannels> out{};
  daq::InputFrame in;
  double t = 0.0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < n; ++i) out[i] = 0.01 * static_cast<double>(i) + t;
    (void)(*plant)->write_outputs(out, true, monotonic_ns());
    benchmark::DoNotOptimize((*ctl)->read_inputs(in, t, monotonic_ns()));
    t += 1e-3;
  }
}
BENCHMARK(BM_WireFrame)->Arg(6)->Arg(32);

// The same frame through the ring alone (the shared-memory slot's write and read of the
// channels in use, no conversion): what the frame's size costs the transport.
static void BM_RingFrame(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto storage = std::make_unique<daq::WireSignal>();
  shm::SampledSignalWriter<daq::AnalogFrame, daq::kWireDepth> w(storage.get());
  shm::SampledSignalReader<daq::AnalogFrame, daq::kWireDepth> r(storage.get());
  daq::AnalogFrame f{};
  f.count = static_cast<std::uint32_t>(n);
  daq::AnalogFrame got{};
  std::int64_t stamp = 0;
  for (auto _ : state) {
    f.physical[0] = static_cast<double>(stamp);
    (void)w.write(f, ++stamp, daq::analog_frame_bytes(n));
    benchmark::DoNotOptimize(r.read(got, daq::analog_frame_bytes(n)));
  }
}
BENCHMARK(BM_RingFrame)->Arg(6)->Arg(32);

BENCHMARK_MAIN();
