// The identifier's accuracy over long runs, data quality by data quality, in process against
// the real plant (open loop, the two-tone input of identification_two_tone): which error source
// makes theta drift the longer it runs (docs/identification.md).
//   oracle    exact states, the current the plant applied, and the model's own derivatives as
//             y: least squares on exact data, which must find theta exactly, at any length;
//   exact     exact states and current through the state-variable filters;
//   quantized the 16-bit ADC without noise;
//   noisy     the 16-bit ADC with its 1 LSB rms noise (the rig's default).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "controller/rls.hpp"
#include "controller/theta_identifier.hpp"
#include "daq/adc_model.hpp"
#include "plant_sim/plant_simulator.hpp"
#include "tests/closed_loop.hpp"

using namespace hil;
using namespace hil::control;

namespace {

constexpr double kDt = 1e-3;

enum class Data { kOracle, kExact, kQuantized, kNoisy };
const char* name_of(Data d) {
  switch (d) {
    case Data::kOracle:
      return "oracle";
    case Data::kExact:
      return "exact";
    case Data::kQuantized:
      return "quantized";
    case Data::kNoisy:
      return "noisy";
  }
  return "?";
}

Signal two_tone() {
  Signal s;
  s.kind = SignalKind::kMultiSine;
  s.tone_count = 2;
  s.tones[0] = {4.0, 1.0, 0.0};
  s.tones[1] = {3.0, 5.0, 0.0};
  return s;
}

Theta off_by(const Theta& truth, double fraction) {
  Theta t = truth;
  for (int i = 0; i < kThetaCount; ++i) t[i] *= (i % 2 ? 1.0 + fraction : 1.0 - fraction);
  return t;
}

struct Checkpoint {
  double t_s;
  Theta rel;  // estimate / truth - 1
};

// Theta's relative error at each of the given times (s), identifying open loop from data.
std::vector<Checkpoint> identify(Data data, const std::vector<double>& at_s,
                                 IdentifierSettings s = {}) {
  plant::LoadProfile load;
  auto plant = *plant::PlantSimulator::create(plant::CylinderSettings{}, {}, load, {}, kDt, 1);
  const Theta truth = plant.theta_true();
  s.theta_initial = off_by(truth, 0.3);
  s.dt_s = kDt;
  // The sensors' noise as the rig's loader derives it from the channels.
  const auto channels = hil::testing::default_sensors(data == Data::kNoisy ? 1.0 : 0.0);
  for (std::size_t i = 0; i < 5; ++i) {
    const double lsb = (channels[i].eng_max - channels[i].eng_min) / 65535.0;
    const double nl = data == Data::kNoisy ? 1.0 : 0.0;
    s.sensor_noise_rms[i] =
        data == Data::kOracle || data == Data::kExact ? 0.0 : std::sqrt((nl * nl + 1.0 / 12.0) * lsb * lsb);
    if (const char* only = std::getenv("HIL_ID_ONLY"); only != nullptr && std::atoi(only) != static_cast<int>(i)) {
      s.sensor_noise_rms[i] = 0.0;
    }
    if (std::getenv("HIL_ID_NOCOMP") != nullptr) s.compensate_noise = false;
  }
  ThetaIdentifier id(s);
  // The oracle's rows: least squares on the model's own derivatives.
  Rls<4> row2;
  Rls<3> row3;
  Rls<2> row4;
  const auto& t0 = s.theta_initial;
  row2.reset({t0[kT21], t0[kT22], t0[kT23], t0[kT24]},
             Eigen::Vector4d(t0[kT21], t0[kT22], t0[kT23], t0[kT24]).cwiseAbs(), s.rls);
  row3.reset({t0[kT31], t0[kT32], t0[kT33]}, Eigen::Vector3d(t0[kT31], t0[kT32], t0[kT33]).cwiseAbs(),
             s.rls);
  row4.reset({t0[kT41], t0[kT42]}, Eigen::Vector2d(t0[kT41], t0[kT42]).cwiseAbs(), s.rls);
  const auto sensors = hil::testing::default_sensors(data == Data::kNoisy ? 1.0 : 0.0);
  std::vector<daq::AdcModel> adc;
  std::vector<daq::ChannelScale> dac;
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    adc.emplace_back(sensors[i], 31 * 42 + i);
    dac.emplace_back(sensors[i]);
  }
  const Signal u_of_t = two_tone();
  std::vector<Checkpoint> out;
  std::size_t next = 0;
  double u_prev = 0.0;
  const long n = std::lround(at_s.back() / kDt);
  for (long k = 0; k <= n && next < at_s.size(); ++k) {
    const double t = k * kDt;
    const auto& x = plant.state();
    const double force = plant.load_force_n();
    const double u = u_of_t.evaluate(t)[0];
    if (data == Data::kOracle) {
      // y = x' from the model at this instant, with the current acting now.
      const auto dx = plant.model().derivative(x, u, force);
      const double root = s.valve.orifice_root(x[2], x[3]);
      row2.update(Eigen::Vector4d(-x[0], -x[1], -force, x[2]), dx[1]);
      row3.update(Eigen::Vector3d(-x[1], -x[2], root * x[3]), dx[2]);
      row4.update(Eigen::Vector2d(-x[3], u), dx[3]);
    } else {
      Measurement m{x[0], x[1], x[2], x[3], force};
      if (data != Data::kExact) {
        std::array<double, 5> v{x[0], x[1], x[2], x[3], force};
        static const char* only = std::getenv("HIL_ID_ONLY");  // experiment: one channel
        for (std::size_t i = 0; i < 5; ++i) {
          if (only != nullptr && std::atoi(only) != static_cast<int>(i)) continue;
          v[i] = adc[i].sample(daq::dac_output(dac[i], v[i]), true, t).value;
        }
        m = {v[0], v[1], v[2], v[3], v[4]};
      }
      id.update(m, u_prev, true, t);
    }
    if (k > 0 && std::abs(t - at_s[next]) < 0.5 * kDt) {
      Theta est{};
      if (data == Data::kOracle) {
        const auto a = row2.theta();
        const auto b = row3.theta();
        const auto c = row4.theta();
        est = {a[0], a[1], a[2], a[3], b[0], b[1], b[2], c[0], c[1]};
      } else {
        est = id.theta();
      }
      Checkpoint c{t, {}};
      for (int i = 0; i < kThetaCount; ++i) c.rel[i] = est[i] / truth[i] - 1.0;
      out.push_back(c);
      ++next;
    }
    plant.step(u);
    u_prev = u;
  }
  return out;
}

void print(Data d, const std::vector<Checkpoint>& cs) {
  for (const auto& c : cs) {
    std::printf("%-9s %6.0f s:", name_of(d), c.t_s);
    for (int i = 0; i < kThetaCount; ++i) std::printf(" %s %+.4f%%", kThetaNames[i] + 5, 100 * c.rel[i]);
    std::printf("\n");
  }
}

double worst(const Theta& rel) {
  double w = 0.0;
  for (double r : rel) w = std::max(w, std::abs(r));
  return w;
}

}  // namespace

TEST(IdentificationAccuracy, LeastSquaresOnExactDataFindsThetaAtAnyLength) {
  // No drift at all: the error only falls as the data outweigh the prior (30 % off).
  const auto cs = identify(Data::kOracle, {20.0, 200.0, 600.0});
  print(Data::kOracle, cs);
  std::printf("oracle worst: %.3g at 20 s, %.3g at 200 s, %.3g at 600 s\n", worst(cs[0].rel),
              worst(cs[1].rel), worst(cs[2].rel));
  // Measured 4.4e-6 (theta22, the prior's pull) at 20 s, 4.3e-7 at 200 s, 2.7e-7 at 600 s;
  // bounds 2e-5 and 1e-6, and never larger than before.
  EXPECT_LT(worst(cs[0].rel), 2e-5);
  for (std::size_t i = 1; i < cs.size(); ++i) {
    EXPECT_LT(worst(cs[i].rel), 1e-6) << cs[i].t_s;
    EXPECT_LE(worst(cs[i].rel), worst(cs[i - 1].rel)) << cs[i].t_s;
  }
}

TEST(IdentificationAccuracy, ErrorSourcesOneByOne) {
  for (Data d : {Data::kExact, Data::kQuantized, Data::kNoisy}) print(d, identify(d, {20.0, 200.0, 600.0}));
}
