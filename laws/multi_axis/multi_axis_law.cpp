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
#include "coupled_backstepping.hpp"
#include "leg_reference.hpp"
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
  apply(ma::stewart_of(v.subspan<kBaseRadius, 5>()), s);
#endif
  ma::set_mass(v.subspan<kMass, 8>(), s.body);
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
      home_theta_[i] = leg_theta(home.mass(i, i));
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
    multi_axis_law::leg_references<kLegs>(kin_, direction_, in.reference_ahead, ref);
    multi_axis_law::leg_references<kLegs>(kin_, direction_, in.reference, now);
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
      const double load = kCoupled ? ls.holding_n[i] : home_load_[i];
      // The decentralised legs' model is fixed; the coupled law's mass moves with the pose.
      theta[i] = kCoupled ? leg_theta(ls.mass(i, i)) : home_theta_[i];
      const hil::control::Measurement m{in.read[4 * i], in.read[4 * i + 1], in.read[4 * i + 2],
                                        in.read[4 * i + 3], load};
      // Decentralised: each leg ahead on its own single-axis model (the coupled law carries
      // them ahead together, predict()).
      x[i] =
          kCoupled ? m : hil::control::predict_state(m, theta[i], valve_, u_[i], 0.0, in.ahead_s);
    }
    if constexpr (kCoupled) {
      coupled_.predict(x, ls, theta[0], u_, in.ahead_s);
      coupled_.update(ref, x, ls, theta[0], gains_, low_, high_, u_);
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
  void take(std::span<const double> v) noexcept {
    gains_ = {v[kK1], v[kK2], v[kK3], v[kK4]};
    singular_below_ = v[kSingular];
    for (auto& l : legs_) l.set_gains(gains_);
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
  std::array<hil::Theta, kLegs> home_theta_{};
  std::array<double, kLegs> home_load_{}, low_{}, high_{}, u_{};
  multi_axis_law::CoupledBackstepping<kLegs> coupled_{valve_};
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
