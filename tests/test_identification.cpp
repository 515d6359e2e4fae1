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
#include <random>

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
// plant_substeps: RK4 steps per sample period of the plant (1 as in the rig's default).
std::vector<Checkpoint> identify(Data data, const std::vector<double>& at_s,
                                 IdentifierSettings s = {}, int plant_substeps = 1) {
  plant::LoadProfile load;
  auto plant =
      *plant::PlantSimulator::create(plant::CylinderSettings{}, {}, load, {}, kDt, plant_substeps);
  const Theta truth = plant.theta_true();
  s.theta_initial = off_by(truth, 0.3);
  s.dt_s = kDt;
  // The sensors' noise as the rig's loader derives it from the channels.
  const auto channels = hil::testing::default_sensors(data == Data::kNoisy ? 1.0 : 0.0);
  for (std::size_t i = 0; i < 5; ++i) {
    const double lsb = (channels[i].eng_max - channels[i].eng_min) / 65535.0;
    const double nl = data == Data::kNoisy ? 1.0 : 0.0;
    s.sensor_noise_rms[i] = data == Data::kOracle || data == Data::kExact
                                ? 0.0
                                : std::sqrt((nl * nl + 1.0 / 12.0) * lsb * lsb);
  }
  ThetaIdentifier id(s);
  // The oracle's rows: least squares on the model's own derivatives.
  Rls<4> row2;
  Rls<3> row3;
  Rls<2> row4;
  const auto& t0 = s.theta_initial;
  row2.reset({t0[kT21], t0[kT22], t0[kT23], t0[kT24]},
             Eigen::Vector4d(t0[kT21], t0[kT22], t0[kT23], t0[kT24]).cwiseAbs(), s.rls);
  row3.reset({t0[kT31], t0[kT32], t0[kT33]},
             Eigen::Vector3d(t0[kT31], t0[kT32], t0[kT33]).cwiseAbs(), s.rls);
  row4.reset({t0[kT41], t0[kT42]}, Eigen::Vector2d(t0[kT41], t0[kT42]).cwiseAbs(), s.rls);
  const auto sensors = hil::testing::default_sensors(data == Data::kNoisy ? 1.0 : 0.0);
  std::vector<daq::AdcModel> adc;
  std::vector<daq::ChannelScale> dac;
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    adc.emplace_back(sensors[i], 31 * 42 + i);
    dac.emplace_back(sensors[i]);
  }
  const Signal u_of_t = hil::testing::two_tone();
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
        for (std::size_t i = 0; i < 5; ++i) {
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
    for (int i = 0; i < kThetaCount; ++i)
      std::printf(" %s %+.4f%%", kThetaNames[i] + 5, 100 * c.rel[i]);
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

TEST(IdentificationAccuracy, IntervalMeansAreConsistentOnAFinelyIntegratedPlant) {
  // Exact data of a plant integrated at 0.25 ms: the interval means pair each interval's mean
  // derivative with the regressors' means exactly (the spool's exponential, the kinks where the
  // current steps), so theta is found to the prior's pull and better the longer it runs.
  const std::vector<double> at = {20.0, 200.0, 600.0};
  const auto fine = identify(Data::kExact, at, {}, 4);
  print(Data::kExact, fine);
  // Measured at 600 s: worst 6e-6 (theta31..33), at 20 s 9.7e-5; bound 2e-5 at 600 s. Without
  // the kinks' correction theta22 is +3.5e-4, with a cubic mean of the spool theta41 -3.6e-5.
  EXPECT_LT(worst(fine.back().rel), 2e-5);
  EXPECT_LT(worst(fine.back().rel), worst(fine.front().rel));
  // The same data from the plant at 1 ms, RK4 once per sample as in the rig's default: the
  // plant is itself off Eq. 7 by what least squares reads as theta31..33 -0.093 % (measured);
  // bound: more than 0.05 %. The identification experiments run the plant at 4 substeps.
  const auto coarse = identify(Data::kExact, {600.0}, {}, 1);
  print(Data::kExact, coarse);
  EXPECT_GT(std::abs(coarse.back().rel[kT31]), 5e-4);
}

TEST(IdentificationAccuracy, ErrorSourcesOneByOne) {
  // The state-variable filter's derivative of held samples against the interval means, each on
  // exact, quantised and noisy data: the table of docs/identification.md.
  IdentifierSettings svf;
  svf.method = DerivativeMethod::kStateVariableFilter;
  IdentifierSettings plain;  // interval means without the noise compensation
  plain.compensate_noise = false;
  const std::vector<double> at = {20.0, 200.0, 600.0};
  std::printf("state-variable filter of held samples:\n");
  const auto svf_exact = identify(Data::kExact, at, svf);
  print(Data::kExact, svf_exact);
  print(Data::kNoisy, identify(Data::kNoisy, at, svf));
  std::printf("interval means, no noise compensation:\n");
  print(Data::kNoisy, identify(Data::kNoisy, at, plain));
  std::printf("interval means (the default):\n");
  const auto exact = identify(Data::kExact, at);
  print(Data::kExact, exact);
  print(Data::kQuantized, identify(Data::kQuantized, at));
  const auto noisy = identify(Data::kNoisy, at);
  print(Data::kNoisy, noisy);
  // The cause of the drift: on exact data the filter of held samples puts theta31..33 +2.6 %
  // off at 600 s (measured), growing from +1.5 % at 20 s; the interval means -0.093 % (the
  // plant's own RK4 error at one substep, see above) and falling from -0.10 %. Bounds: above
  // 2 % and below 0.2 %.
  EXPECT_GT(svf_exact.back().rel[kT31], 0.02);
  EXPECT_LT(std::abs(exact.back().rel[kT31]), 0.002);
  EXPECT_LT(std::abs(exact.back().rel[kT31]), std::abs(exact.front().rel[kT31]));
  // Noisy at 600 s: theta22 -0.83 %, theta31 -0.68 % measured; bound 1 %.
  EXPECT_LT(std::abs(noisy.back().rel[kT22]), 0.01);
  EXPECT_LT(std::abs(noisy.back().rel[kT31]), 0.01);
}

TEST(BiasCompensatedLeastSquares, HoldsADirectionTheNoiseOutweighsAndLearnsTheOthers) {
  // y = phi . theta with phi = (a, a + e b): the data excite a strongly and (e = 1e-3) the
  // difference barely. Noise on the regressors of variance var: along the weak direction the
  // data's information is far below min_snr times the noise's, so the estimate stays at the
  // anchor there, while the strong direction (theta1 + theta2) is learned.
  Rls<2> rls;
  RlsSettings st;
  rls.reset({1.0, 1.0}, {1.0, 1.0}, st);
  const Eigen::Vector2d truth(2.0, 1.0);
  const double var = 1e-6;
  std::mt19937_64 rng(7);  // seeded: the same noise every run
  std::normal_distribution<double> noise(0.0, std::sqrt(var));
  for (int k = 0; k < 20000; ++k) {
    const double a = std::sin(0.01 * k), b = std::cos(0.037 * k);
    const Eigen::Vector2d phi(a, a + 1e-3 * b);
    const Eigen::Vector2d measured = phi + Eigen::Vector2d(noise(rng), noise(rng));
    rls.update(measured, phi.dot(truth), Eigen::Vector2d(var, var), Eigen::Vector2d::Zero());
  }
  int held = 0;
  const Eigen::Vector2d anchor(1.0, 1.0);
  const Eigen::Vector2d est = rls.theta_compensated(anchor, 50.0, &held);
  EXPECT_EQ(held, 1);
  // The strong direction: theta1 + theta2 (the sum a multiplies) learned to 1e-3 of it.
  EXPECT_NEAR(est[0] + est[1], truth[0] + truth[1], 3e-3);
  // The weak one, theta1 - theta2, stays at the anchor's (0), not the truth's (1).
  EXPECT_NEAR(est[0] - est[1], 0.0, 1e-3);
  // Without the noise the same data tell the weak direction too.
  Rls<2> clean;
  clean.reset({1.0, 1.0}, {1.0, 1.0}, st);
  for (int k = 0; k < 20000; ++k) {
    const double a = std::sin(0.01 * k), b = std::cos(0.037 * k);
    const Eigen::Vector2d phi(a, a + 1e-3 * b);
    clean.update(phi, phi.dot(truth), Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero());
  }
  const Eigen::Vector2d told = clean.theta_compensated(anchor, 50.0, &held);
  EXPECT_EQ(held, 0);
  EXPECT_NEAR(told[0], truth[0], 1e-3);
  EXPECT_NEAR(told[1], truth[1], 1e-3);
}
