// Laws for several cylinders on one rigid body (README.md beside this file). One source, four
// laws (CMakeLists.txt): for the Stewart platform (legs a1..a6) and the two-actuator beam (legs
// left, right), each
// - decentralised (*_backstepping): the paper's four-step backstepping per actuator on its
//   own length, each leg a single-axis cylinder carrying a constant mass and load (its share of
//   the nominal, centred body at home);
// - coupled (*_coupled): the same four steps per leg, its mass and load from the body's model
//   through the Jacobian at the measured pose: the legs' mass matrix M_L = J^-T M J^-1 and the
//   holding forces f_g = -J^-T W_g, so that each leg's load is its share of the weight plus the
//   inertial forces the other legs' accelerations ask of it.
// The reference is a pose: the rig's reference x_d (its sine, steps, ...) times the pose
// direction d (pose = d x_d), turned into leg references by inverse kinematics; the legs'
// reference derivatives follow by the chain rule from x_d's.
#include <Eigen/LU>

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "controller/backstepping.hpp"
#include "controller/law.hpp"
#include "controller/state_predictor.hpp"
#include "multi_axis/body_dynamics.hpp"
#include "multi_axis/geometry.hpp"

namespace {

using hil::control::LawContext;
using hil::control::LawInput;
using hil::control::LawKey;
using hil::control::LawStart;
using hil::control::SignalClaim;
namespace ma = hil::multi_axis;

#ifdef MULTI_AXIS_BEAM
constexpr int kLegs = 2;
#define LEG_SIGNALS(leg)                                                            \
  {"position_" leg, "m"}, {"velocity_" leg, "m/s"}, {"load_pressure_" leg, "Pa"}, { \
    "spool_" leg, "m"                                                               \
  }
constexpr SignalClaim kReads[] = {LEG_SIGNALS("left"), LEG_SIGNALS("right")};
constexpr SignalClaim kWrites[] = {{"valve_current_left", "mA"}, {"valve_current_right", "mA"}};
constexpr std::array<const char*, 4> kSignals = {"ref_leg1", "ref_leg2", "conditioning", "x_d"};
constexpr const char* kOutput = "position_left";
#else
constexpr int kLegs = 6;
#define LEG_SIGNALS(leg)                                                            \
  {"position_" leg, "m"}, {"velocity_" leg, "m/s"}, {"load_pressure_" leg, "Pa"}, { \
    "spool_" leg, "m"                                                               \
  }
constexpr SignalClaim kReads[] = {LEG_SIGNALS("a1"), LEG_SIGNALS("a2"), LEG_SIGNALS("a3"),
                                  LEG_SIGNALS("a4"), LEG_SIGNALS("a5"), LEG_SIGNALS("a6")};
constexpr SignalClaim kWrites[] = {{"valve_current_a1", "mA"}, {"valve_current_a2", "mA"},
                                   {"valve_current_a3", "mA"}, {"valve_current_a4", "mA"},
                                   {"valve_current_a5", "mA"}, {"valve_current_a6", "mA"}};
constexpr std::array<const char*, 8> kSignals = {"ref_leg1", "ref_leg2", "ref_leg3",     "ref_leg4",
                                                 "ref_leg5", "ref_leg6", "conditioning", "x_d"};
constexpr const char* kOutput = "position_a1";
#endif
#ifdef MULTI_AXIS_COUPLED
constexpr bool kCoupled = true;
#else
constexpr bool kCoupled = false;
#endif

enum Key : int {
  kK1,
  kK2,
  kK3,
  kK4,
  kDirection,  // six: x, y, z, roll, pitch, yaw per unit of the reference
  kBaseRadius = kDirection + 6,
  kPlatformRadius,
  kBaseSpread,
  kPlatformSpread,
  kHeight,
  kHalfSpan,
  kMass,
  kInertia,                // three
  kCentre = kInertia + 3,  // three
  kGravity = kCentre + 3,
  kSingular,
  kKeyCount
};
constexpr std::array<LawKey, kKeyCount> kKeys = {{
    {"k1", 160.0, 1e-3, 1e4, true, false, "step 1 (length) gain, 1/s (Table 5)"},
    {"k2", 160.0, 1e-3, 1e4, true, false, "step 2 (rate) gain, 1/s"},
    {"k3", 320.0, 1e-3, 1e4, true, false, "step 3 (load pressure) gain, 1/s"},
    {"k4", 320.0, 1e-3, 1e4, true, false, "step 4 (spool) gain, 1/s"},
    {"d_x", 0.0, -10.0, 10.0, false, false, "pose x per unit of the reference, m/unit"},
    {"d_y", 0.0, -10.0, 10.0, false, false, "pose y per unit of the reference, m/unit"},
    {"d_z", 1.0, -10.0, 10.0, false, false, "pose z (heave) per unit of the reference, m/unit"},
    {"d_roll", 0.0, -10.0, 10.0, false, false, "roll per unit of the reference, rad/unit"},
    {"d_pitch", 0.0, -10.0, 10.0, false, false, "pitch per unit of the reference, rad/unit"},
    {"d_yaw", 0.0, -10.0, 10.0, false, false, "yaw per unit of the reference, rad/unit"},
    // The law's view of the rig (multi_axis/geometry.hpp; the plant's [plant.geometry]).
    {"base_radius_m", 1.0, 0.01, 100.0, false, false, "Stewart: base joints' circle"},
    {"platform_radius_m", 0.5, 0.01, 100.0, false, false, "Stewart: platform joints' circle"},
    {"base_spread_deg", 15.0, 0.0, 60.0, false, false, "Stewart: base joints at 120 k -+ this"},
    {"platform_spread_deg", 45.0, 0.0, 60.0, false, false, "Stewart: platform joints"},
    {"height_m", 1.0, 0.01, 100.0, false, false, "the body's origin above the base at home"},
    {"half_span_m", 0.6, 0.01, 100.0, false, false, "beam: actuators at x = -+ this"},
    {"mass_kg", 600.0, 1e-3, 1e7, false, false, "the body with its payload"},
    {"inertia_x_kg_m2", 60.0, 1e-6, 1e8, false, false, "principal, about the centre of mass"},
    {"inertia_y_kg_m2", 60.0, 1e-6, 1e8, false, false, ""},
    {"inertia_z_kg_m2", 100.0, 1e-6, 1e8, false, false, ""},
    {"centre_x_m", 0.0, -100.0, 100.0, false, false, "the centre of mass, body frame (coupled)"},
    {"centre_y_m", 0.0, -100.0, 100.0, false, false, ""},
    {"centre_z_m", 0.0, -100.0, 100.0, false, false, ""},
    {"gravity_m_s2", 9.81, 0.0, 100.0, false, false, "along -z"},
    {"singular_below", 0.02, 0.0, 1.0, false, false,
     "coupled: the Jacobian's Hadamard ratio below which the pose counts as singular"},
}};

constexpr hil::control::LawNeeds kNeeds{.live_theta = false,
                                        .prediction = false,
                                        .reads = kReads,
                                        .writes = kWrites,
                                        .model = false,
                                        .reference = "ref_leg1",
                                        .output = kOutput};

// The rig as the law sees it, from its keys.
ma::MultiAxisSettings rig_of(std::span<const double> v) {
  ma::MultiAxisSettings s;
#ifdef MULTI_AXIS_BEAM
  apply(ma::BeamGeometry{.half_span_m = v[kHalfSpan], .height_m = v[kHeight]}, s);
#else
  apply(ma::StewartGeometry{.base_radius_m = v[kBaseRadius],
                            .platform_radius_m = v[kPlatformRadius],
                            .base_spread_deg = v[kBaseSpread],
                            .platform_spread_deg = v[kPlatformSpread],
                            .height_m = v[kHeight]},
        s);
#endif
  s.body.mass_kg = v[kMass];
  s.body.inertia_kg_m2 = {v[kInertia], v[kInertia + 1], v[kInertia + 2]};
  s.body.centre_of_mass_m = {v[kCentre], v[kCentre + 1], v[kCentre + 2]};
  s.body.gravity_m_s2 = v[kGravity];
  return s;
}

// Theta of one leg as a single-axis cylinder (Table 1's) carrying mass_kg.
hil::Theta leg_theta(double mass_kg) noexcept {
  hil::plant::CylinderSettings c;
  c.load_mass_kg = mass_kg;
  return c.theta();
}

class MultiAxisLaw final : public hil::control::Law {
 public:
  explicit MultiAxisLaw(const LawContext& c) : rig_(rig_of(c.values)), kin_(rig_), valve_(c.valve) {
    if (auto ok = rig_.validate(); !ok) throw std::runtime_error(ok.error().message);
    if (kin_.legs() != kLegs || static_cast<int>(kin_.free().size()) != kLegs) {
      throw std::runtime_error("the law needs as many legs as the body has free coordinates");
    }
    for (int i = 0; i < 6; ++i) direction_[i] = c.values[kDirection + i];
    for (int i = 0; i < kLegs; ++i) {
      const auto& r = c.write_range[static_cast<std::size_t>(i)];
      low_[i] = r.min;
      high_[i] = r.max;
    }
    // The decentralised law's legs: the centred body's share at home, fixed.
    ma::BodySettings centred = rig_.body;
    centred.centre_of_mass_m.setZero();
    const ma::LegSpace home = ma::leg_space(kin_, centred, ma::Pose::Zero());
    if (!(home.conditioning > c.values[kSingular])) {
      throw std::runtime_error("the geometry is singular at home (Hadamard ratio " +
                               std::to_string(home.conditioning) + ")");
    }
    for (int i = 0; i < kLegs; ++i) {
      home_mass_[i] = home.mass(i, i);
      home_load_[i] = home.holding_n[i];
    }
    take(c.values);
  }

  void reset(const LawStart& from) noexcept override {
    pose_.setZero();
    u_.fill(from.u_ma);
  }
  void retune(std::span<const double> v) noexcept override { take(v); }
  [[nodiscard]] std::span<const double> signals() const noexcept override { return signals_; }
  [[nodiscard]] std::span<const double> commands() const noexcept override { return u_; }

  double step(const LawInput& in) noexcept override {
    // The legs' references at the instant the command acts (in.ahead_s after the measured
    // one), and each leg's state predicted there with its own model, as the rig's
    // backstepping does; the record keeps the references at the measured instant.
    std::array<hil::control::Derivatives, kLegs> ref{}, now{};
    leg_references(in.reference_ahead, ref);
    leg_references(in.reference, now);
    ma::LegVector length = ma::LegVector::Zero();
    for (int i = 0; i < kLegs; ++i) length[i] = kin_.home_lengths()[i] + in.read[4 * i];
    ma::LegSpace ls;
    if constexpr (kCoupled) {
      // The pose from the measured lengths (from the last one: a few Gauss-Newton steps).
      if (!kin_.forward(length, pose_, 8)) pose_.setZero();
      ls = ma::leg_space(kin_, rig_.body, pose_);
      // Near a singular pose the legs cannot steer the body: no command from here on (the
      // rig's safe state, an event, exit 5), rather than forces that grow without bound.
      if (!(ls.conditioning > singular_below_)) singular_ = true;
      if (singular_) {
        signals_[kLegs] = ls.conditioning;
        u_.fill(std::numeric_limits<double>::quiet_NaN());
        return u_[0];
      }
    }
    std::array<hil::control::Measurement, kLegs> x{};
    std::array<hil::Theta, kLegs> theta{};
    for (int i = 0; i < kLegs; ++i) {
      const double mass = kCoupled ? ls.mass(i, i) : home_mass_[i];
      const double load = kCoupled ? ls.holding_n[i] : home_load_[i];
      theta[i] = leg_theta(mass);
      const hil::control::Measurement m{in.read[4 * i], in.read[4 * i + 1], in.read[4 * i + 2],
                                        in.read[4 * i + 3], load};
      // Decentralised: each leg ahead on its own single-axis model (the coupled law carries
      // them ahead together, predict()).
      x[i] =
          kCoupled ? m : hil::control::predict_state(m, theta[i], valve_, u_[i], 0.0, in.ahead_s);
    }
    if constexpr (kCoupled) {
      predict(x, ls, theta[0], in.ahead_s);
      coupled(ref, x, ls, theta[0]);
    } else {
      for (int i = 0; i < kLegs; ++i) {
        u_[i] = std::clamp(legs_[i].update(ref[i], x[i], theta[i], 0.0, u_[i]), low_[i], high_[i]);
      }
    }
    for (int i = 0; i < kLegs; ++i) signals_[i] = now[i][0];
    signals_[kLegs] = kCoupled ? ls.conditioning : 0.0;
    signals_[kLegs + 1] = in.reference[0];
    return u_[0];
  }

 private:
  using Vec = Eigen::Matrix<double, kLegs, 1>;

  // The paper's four steps (controller/backstepping.cpp) with the single cylinder's mass and
  // load replaced by the body's through the Jacobian: steps 1-2 as one vector equation,
  //   M_L L'' = A p - k x - b L' - f_g     (the model's leg accelerations)
  //   a2 = (M_L (k1k2 (r - x1) + (k1 + k2)(r' - x2) + r'') + k x1 + b x2 + f_g) / A
  // (the load pressures that give every leg its asked acceleration together), its first two
  // derivatives along the model; steps 3-4 per leg's chamber and valve, as the paper's.
  void coupled(const std::array<hil::control::Derivatives, kLegs>& r,
               const std::array<hil::control::Measurement, kLegs>& m, const ma::LegSpace& ls,
               const hil::Theta& th) noexcept {
    const auto [k1, k2, k3, k4] = gains_;
    const double kk = k1 * k2, ks = k1 + k2, a = area_m2_, kc = spring_n_m_, bc = damper_n_s_m_;
    const double ps = valve_.supply_pressure_pa, ka = valve_.tanh_gain_per_m;
    const Eigen::Matrix<double, kLegs, kLegs> ml = ls.mass.topLeftCorner<kLegs, kLegs>();
    const auto solve = ml.partialPivLu();
    Vec x1, x2, x3, x4, hold, g, tanh4, dx3, dx4, r0, r1, r2, r3, r4;
    for (int i = 0; i < kLegs; ++i) {
      x1[i] = m[i].position_m;
      x2[i] = m[i].velocity_m_per_s;
      x3[i] = m[i].load_pressure_pa;
      x4[i] = m[i].spool_position_m;
      hold[i] = ls.holding_n[i];
      tanh4[i] = std::tanh(ka * x4[i]);
      g[i] = std::max(std::sqrt(std::abs(ps - tanh4[i] * x3[i])), 1e-3 * std::sqrt(ps));
      dx3[i] = -th[hil::kT31] * x2[i] - th[hil::kT32] * x3[i] + th[hil::kT33] * g[i] * x4[i];
      dx4[i] = -th[hil::kT41] * x4[i] + th[hil::kT42] * u_[i];
      r0[i] = r[i][0];
      r1[i] = r[i][1];
      r2[i] = r[i][2];
      r3[i] = r[i][3];
      r4[i] = r[i][4];
    }
    const Vec dx2 = solve.solve(a * x3 - kc * x1 - bc * x2 - hold);
    const Vec ddx2 = solve.solve(a * dx3 - kc * x2 - bc * dx2);
    const Vec a2 = (ml * (kk * (r0 - x1) + ks * (r1 - x2) + r2) + kc * x1 + bc * x2 + hold) / a;
    const Vec da2 = (ml * (kk * (r1 - x2) + ks * (r2 - dx2) + r3) + kc * x2 + bc * dx2) / a;
    const Vec dda2 = (ml * (kk * (r2 - dx2) + ks * (r3 - ddx2) + r4) + kc * dx2 + bc * ddx2) / a;
    for (int i = 0; i < kLegs; ++i) {
      const double e3 = x3[i] - a2[i];
      const double n = -k3 * e3 + da2[i] + th[hil::kT31] * x2[i] + th[hil::kT32] * x3[i];
      const double dn =
          -k3 * (dx3[i] - da2[i]) + dda2[i] + th[hil::kT31] * dx2[i] + th[hil::kT32] * dx3[i];
      const double a3 = n / (th[hil::kT33] * g[i]);
      const double s = ps - tanh4[i] * x3[i];
      const double ds = -ka * (1.0 - tanh4[i] * tanh4[i]) * dx4[i] * x3[i] - tanh4[i] * dx3[i];
      const double dg = (s >= 0.0 ? 1.0 : -1.0) * ds / (2.0 * g[i]);
      const double da3 = (dn * g[i] - n * dg) / (th[hil::kT33] * g[i] * g[i]);
      const double u = (-k4 * (x4[i] - a3) + da3 + th[hil::kT41] * x4[i]) / th[hil::kT42];
      u_[i] = std::isfinite(u) ? std::clamp(u, low_[i], high_[i]) : 0.0;
    }
  }

  // The legs' states carried ahead_s forward together on the body's model (M_L), each valve's
  // command in force held (RK4, steps of at most 0.25 ms): the measured states, not the
  // single-leg predictions (the legs move each other).
  void predict(std::array<hil::control::Measurement, kLegs>& m, const ma::LegSpace& ls,
               const hil::Theta& th, double horizon_s) const noexcept {
    if (!(horizon_s > 0.0)) return;
    using State = Eigen::Matrix<double, 4 * kLegs, 1>;
    const Eigen::Matrix<double, kLegs, kLegs> ml = ls.mass.topLeftCorner<kLegs, kLegs>();
    const auto solve = ml.partialPivLu();
    const double ps = valve_.supply_pressure_pa, ka = valve_.tanh_gain_per_m;
    const auto f = [&](const State& x) {
      State d;
      Vec net;
      for (int i = 0; i < kLegs; ++i) {
        const double x1 = x[4 * i], x2 = x[4 * i + 1], x3 = x[4 * i + 2], x4 = x[4 * i + 3];
        net[i] = area_m2_ * x3 - spring_n_m_ * x1 - damper_n_s_m_ * x2 - ls.holding_n[i];
        const double g = std::sqrt(std::abs(ps - std::tanh(ka * x4) * x3));
        d[4 * i] = x2;
        d[4 * i + 2] = -th[hil::kT31] * x2 - th[hil::kT32] * x3 + th[hil::kT33] * g * x4;
        d[4 * i + 3] = -th[hil::kT41] * x4 + th[hil::kT42] * u_[i];
      }
      const Vec acc = solve.solve(net);
      for (int i = 0; i < kLegs; ++i) d[4 * i + 1] = acc[i];
      return d;
    };
    State x;
    for (int i = 0; i < kLegs; ++i) {
      x.segment<4>(4 * i) << m[i].position_m, m[i].velocity_m_per_s, m[i].load_pressure_pa,
          m[i].spool_position_m;
    }
    const int steps = std::max(1, static_cast<int>(std::ceil(horizon_s / 0.25e-3)));
    const double h = horizon_s / steps;
    for (int k = 0; k < steps; ++k) {
      const State a = f(x), b = f(x + 0.5 * h * a), c = f(x + 0.5 * h * b), d = f(x + h * c);
      x += h / 6.0 * (a + 2.0 * b + 2.0 * c + d);
    }
    for (int i = 0; i < kLegs; ++i) {
      m[i].position_m = x[4 * i];
      m[i].velocity_m_per_s = x[4 * i + 1];
      m[i].load_pressure_pa = x[4 * i + 2];
      m[i].spool_position_m = x[4 * i + 3];
    }
  }

  void take(std::span<const double> v) noexcept {
    gains_ = {v[kK1], v[kK2], v[kK3], v[kK4]};
    singular_below_ = v[kSingular];
    for (auto& l : legs_) l.set_gains(gains_);
  }

  // Leg i's length reference (less its length at home) and its first four derivatives, from
  // x_d's: L_i(d x_d) by the chain rule, g = L_i(d s) differentiated in s by central
  // differences (a known smooth function of the geometry, not a measured signal).
  void leg_references(const hil::control::Derivatives& s,
                      std::array<hil::control::Derivatives, kLegs>& ref) const noexcept {
    constexpr double h = 1e-2;
    std::array<ma::LegVector, 5> g;
    for (int j = 0; j < 5; ++j) g[j] = kin_.lengths(ma::Pose(direction_ * (s[0] + (j - 2) * h)));
    const double s1 = s[1], s2 = s[2], s3 = s[3], s4 = s[4];
    for (int i = 0; i < kLegs; ++i) {
      const double fm2 = g[0][i], fm1 = g[1][i], f0 = g[2][i], f1 = g[3][i], f2 = g[4][i];
      const double d1 = (-f2 + 8.0 * f1 - 8.0 * fm1 + fm2) / (12.0 * h);
      const double d2 = (f1 - 2.0 * f0 + fm1) / (h * h);
      const double d3 = (f2 - 2.0 * f1 + 2.0 * fm1 - fm2) / (2.0 * h * h * h);
      const double d4 = (f2 - 4.0 * f1 + 6.0 * f0 - 4.0 * fm1 + fm2) / (h * h * h * h);
      ref[i][0] = f0 - kin_.home_lengths()[i];
      ref[i][1] = d1 * s1;
      ref[i][2] = d2 * s1 * s1 + d1 * s2;
      ref[i][3] = d3 * s1 * s1 * s1 + 3.0 * d2 * s1 * s2 + d1 * s3;
      ref[i][4] = d4 * s1 * s1 * s1 * s1 + 6.0 * d3 * s1 * s1 * s2 +
                  d2 * (3.0 * s2 * s2 + 4.0 * s1 * s3) + d1 * s4;
    }
  }

  ma::MultiAxisSettings rig_;
  ma::Kinematics kin_;
  hil::control::ValveConstants valve_;
  ma::Pose direction_ = ma::Pose::Zero();
  ma::Pose pose_ = ma::Pose::Zero();
  hil::control::BacksteppingGains gains_{};
  double singular_below_ = 0.0;
  bool singular_ = false;  // the pose came near a singular one: latched for the run
  std::array<hil::control::Backstepping, kLegs> legs_ = make_legs();
  std::array<double, kLegs> home_mass_{}, home_load_{}, low_{}, high_{}, u_{};
  // Table 1's cylinder, every leg's (the law's model of it).
  const double area_m2_ = hil::plant::CylinderSettings{}.piston_area_m2();
  const double spring_n_m_ = hil::plant::CylinderSettings{}.spring_stiffness_n_per_m;
  const double damper_n_s_m_ = hil::plant::CylinderSettings{}.damping_n_s_per_m;
  std::array<double, kSignals.size()> signals_{};

  std::array<hil::control::Backstepping, kLegs> make_legs() const noexcept {
    return [this]<std::size_t... I>(std::index_sequence<I...>) {
      return std::array<hil::control::Backstepping, kLegs>{
          ((void)I, hil::control::Backstepping({160, 160, 320, 320}, valve_, 1e9))...};
    }
    (std::make_index_sequence<kLegs>{});
  }
};

}  // namespace

#if defined(MULTI_AXIS_BEAM) && defined(MULTI_AXIS_COUPLED)
HIL_EXPORT_LAW(MultiAxisLaw, "beam_coupled",
               "beam: backstepping per actuator with the body's model through the Jacobian", kKeys,
               kSignals, kNeeds)
#elif defined(MULTI_AXIS_BEAM)
HIL_EXPORT_LAW(MultiAxisLaw, "beam_backstepping",
               "beam: the paper's backstepping per actuator on its own length", kKeys, kSignals,
               kNeeds)
#elif defined(MULTI_AXIS_COUPLED)
HIL_EXPORT_LAW(MultiAxisLaw, "stewart_coupled",
               "Stewart platform: backstepping per actuator with the body's model through the "
               "Jacobian",
               kKeys, kSignals, kNeeds)
#else
HIL_EXPORT_LAW(MultiAxisLaw, "stewart_backstepping",
               "Stewart platform: the paper's backstepping per actuator on its own length", kKeys,
               kSignals, kNeeds)
#endif
