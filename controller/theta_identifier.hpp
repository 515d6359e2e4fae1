#pragma once
// Online identification of theta (paper Eq. 10, 13): one RLS estimator per state equation,
// over the block structure of Psi:
//   y2 = x2' = [-x1, -x2, -F_L, x3]                       . [th21, th22, th23, th24]
//   y3 = x3' = [-x2, -x3, sqrt(|p_s - tanh(k_a x4) x3|) x4] . [th31, th32, th33]
//   y4 = x4' = [-x4, u]                                    . [th41, th42]
// The derivatives y come from a state-variable filter applied to both sides (default) or from
// the paper's backward difference (kept because it reproduces the paper's bias).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "controller/identifier_settings.hpp"
#include "controller/measurement.hpp"
#include "controller/rls.hpp"
#include "controller/state_variable_filter.hpp"
#include "core/expected.hpp"
#include "core/theta.hpp"

namespace hil::control {

/// The three row estimators and their excitation monitor. @rt for update().
class ThetaIdentifier {
 public:
  static constexpr int kRows = 3;
  /// @nonrt
  explicit ThetaIdentifier(const IdentifierSettings& s);

  /// @rt One sample: m measured at instant t_s (own clock), u_prev_ma the valve current held
  /// over the period before it.
  /// valid: the sensor guard found the sample fit to learn from. An invalid sample (or a
  /// non-finite one) freezes the estimates; learning resumes, with restarted filters, once the
  /// data have been valid for settings.resume_after_s.
  /// The identifier knows nothing of the plant's sample numbers (the wire contract): a gap
  /// (a stall of either process, a sample missed as the clocks slip) is the time between two
  /// instants, in own periods. Across it the filters run on the samples' straight line with
  /// the currents that acted (note_current); the loop gives only samples whose time it knows.
  void update(const Measurement& m, double u_prev_ma, bool valid, double t_s) noexcept;
  /// @rt The valve current that acts over the own period ending at t_s, told as each command
  /// is written, learning from its sample or not; a period no command was told for held the
  /// one before (the loop did not run: the plant held the last command).
  void note_current(double t_s, double u_ma) noexcept {
    const long k = std::lround(t_s / s_.dt_s);
    const auto i = static_cast<std::size_t>(k) % kCurrents;
    current_k_[i] = k;
    current_ma_[i] = u_ma;
  }
  /// @nonrt Restart from a theta (e.g. after a detected change), keeping the settings.
  void reset(const Theta& theta0) noexcept;
  /// @rt Back to what a copy of this identifier had learned (IdentifierCheckpoints), keeping
  /// the valve currents told since: they are what the loop wrote, not what it learned.
  void restore(const ThetaIdentifier& copy) noexcept {
    const auto k = current_k_;
    const auto ma = current_ma_;
    *this = copy;
    current_k_ = k;
    current_ma_ = ma;
  }

  /// @rt Current estimate.
  [[nodiscard]] const Theta& theta() const noexcept { return theta_; }
  /// @rt Condition numbers of rows 2, 3, 4 at the last monitor evaluation.
  [[nodiscard]] const std::array<double, kRows>& condition() const noexcept { return cond_; }
  /// @rt True when every row passed the excitation monitor.
  [[nodiscard]] bool trusted() const noexcept;
  /// @rt RLS updates so far.
  [[nodiscard]] long updates() const noexcept { return row2_.samples(); }
  /// @rt Directions of rows 2, 3, 4 whose information is too little to tell from the noise's
  /// bias, where the estimate is held (IdentifierSettings::min_direction_snr).
  [[nodiscard]] const std::array<int, kRows>& held_directions() const noexcept {
    return held_directions_;
  }
  /// @rt The weakest direction's information over the noise's, per row (summary telemetry).
  [[nodiscard]] std::array<double, kRows> weakest_snr() const noexcept {
    return {row2_.weakest_snr(), row3_.weakest_snr(), row4_.weakest_snr()};
  }
  /// @rt True while frozen by invalid data (and until it has been valid for resume_after_s).
  [[nodiscard]] bool frozen() const noexcept { return frozen_; }

  /// kIntervalMeans: each equation is the interval [t_kA, t_kB] between the middle samples of
  /// a stencil of kStencil; it is complete kStencil - 1 - kB samples after its end.
  static constexpr int kStencil = 6, kA = kStencil / 2 - 1, kB = kStencil / 2;

 private:
  enum Signal { kX1, kX2, kX3, kX4, kF, kU, kRoot, kSignals };
  void restart_filters(const Measurement& m, double u_ma) noexcept;
  void publish() noexcept;

  IdentifierSettings s_;
  SvfCoefficients svf_{};
  std::array<StateVariableFilter, kSignals> filter_{};
  Rls<4> row2_;
  Rls<3> row3_;
  Rls<2> row4_;
  Theta theta_{};
  std::array<double, kRows> cond_{INFINITY, INFINITY, INFINITY};
  std::array<int, kRows> held_directions_{};
  Measurement prev_{};
  double t_prev_s_ = 0.0;  // the instant of prev_
  int held_ = 0;           // samples the estimators still wait after a stall's gap
  int stall_hold_ = 0;     // how many (settings.stall_hold_s)
  static constexpr std::size_t kCurrents = 128;  // own periods of currents kept: a 128 ms gap
  std::array<long, kCurrents> current_k_{};      // the period each slot holds
  std::array<double, kCurrents> current_ma_{};
  void bridge(const Measurement& m, long periods) noexcept;
  // kIntervalMeans: the last kStencil samples' filter inputs (oldest first), how many are in,
  // the valve currents of the last intervals, and the filters of the intervals' mean
  // derivatives of x2, x3, x4. Returns whether an interval's equation is complete.
  bool interval_means(const Measurement& m, double u_prev_ma) noexcept;
  // What white noise on one sample does to the filtered sequences (kIntervalMeans): the
  // variance gain of a regressor from the quadrature, of the spool's exponential mean, of the
  // orifice regressor, and the covariance gains of a mean rate with its own signal's regressor.
  // The spool's weights are those of theta_initial's theta41: at the rig's theta41 h = 0.02 a
  // 30 % error moves them by 5e-4 of themselves.
  struct NoiseGains {
    double mean = 0.0, spool_mean = 0.0, orifice = 0.0, rate_with_mean = 0.0,
           rate_with_spool_mean = 0.0;
  } gains_{};
  // What each row's regressors' noise is, and its covariance with y's (learn()): constant but
  // for the orifice regressor's, which scales with the orifice root at the sample.
  struct RowNoise {
    Eigen::Vector4d var2, cov2;
    std::array<double, 2> var3_signals{};  // x2's and x3's in row 3
    Eigen::Vector3d cov3;
    Eigen::Vector2d var4, cov4;
  } row_noise_{};
  [[nodiscard]] static RowNoise row_noise(const std::array<double, 5>& noise_rms,
                                          const NoiseGains& g);
  [[nodiscard]] static NoiseGains noise_gains(const SvfCoefficients& c, double dt_s,
                                              double lambda_rad_per_s, double spool_rate_per_s);
  void learn(const Eigen::Vector4d& phi2, double y2, const Eigen::Vector3d& phi3, double y3,
             const Eigen::Vector2d& phi4, double y4) noexcept;
  [[nodiscard]] bool compensating() const noexcept {
    return s_.compensate_noise && s_.method == DerivativeMethod::kIntervalMeans;
  }
  std::array<std::array<double, kSignals>, kStencil> stencil_{};
  int stencil_n_ = 0;
  // The orifice flow root x4's gains in x4 and in x3 at each stencil sample: computed once, as
  // the sample enters the stencil (a tanh and a sqrt each).
  struct FlowGains {
    double root = 0.0;  // the orifice root itself, sqrt(|p_s - tanh(k_a x4) x3|)
    double per_x4 = 0.0, per_x3 = 0.0;
  };
  std::array<FlowGains, kStencil> flow_gains_{};
  [[nodiscard]] static FlowGains orifice_flow_gains(const ValveConstants& v, double x3,
                                                    double x4) noexcept;
  std::array<double, 3> kink_h_power_{};            // h^2, h^3, h^4: the kinks' scale in x3, x2, x1
  std::array<double, kStencil - 1> currents_ma_{};  // [i]: the current held over [t_i, t_i+1]
  // x3's interval mean and its values inside the interval, with the kinks where the current
  // steps taken out (orifice_flow_mean, interval_means).
  struct Kinks {
    std::array<double, kStencil> jump2{};  // the jump of x3's second derivative, Pa/s^2
    std::array<double, kStencil> jump3{};  // of its third, Pa/s^3
    // Sample j's kinks at t_periods (sample periods from the stencil's first), Pa.
    [[nodiscard]] double at(int j, double t_periods, double h) const noexcept;
  };
  [[nodiscard]] Kinks kinks() const noexcept;
  // a: theta41 h, span: 1 - e^-a (the spool's exponential over the interval).
  [[nodiscard]] double orifice_flow_mean(const Kinks& k, double a, double span) const noexcept;
  std::array<StateVariableFilter, 3> mean_rate_{};
  // The filters' inputs for a sample, and the valve current held before it.
  std::array<double, kSignals> inputs(const Measurement& m, double u_ma) const noexcept;
  std::array<double, kSignals> inputs(const Measurement& m, double u_ma,
                                      double orifice_root) const noexcept;
  double u_prev2_ = 0.0;  // u held over [t_k-2, t_k-1)
  bool started_ = false;
  bool frozen_ = false;
  long healthy_run_ = 0;  // valid samples since the last invalid one, while frozen
  long resume_samples_ = 0;
  int warmup_ = 0;  // samples to skip while the filters settle
  long count_ = 0;
};

}  // namespace hil::control
