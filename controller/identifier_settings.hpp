#pragma once
// The identifier's settings (RLS of Eq. 10 with state-variable filters), apart from the classes
// so that the loader includes only them.
#include <array>

#include "controller/measurement.hpp"
#include "core/expected.hpp"
#include "core/theta.hpp"

namespace hil::control {

/// Settings shared by every row.
struct RlsSettings {
  double forgetting = 1.0;          ///< lambda in (0, 1]; 1 reproduces the paper
  double initial_covariance = 1e6;  ///< P0 = p0 I on the scaled parameters (a weak prior)
  double max_trace = 1e8;           ///< covariance bound (anti wind-up under forgetting)
};

/// How y = [x2', x3', x4'] is obtained from sampled signals.
enum class DerivativeMethod {
  /// Each sample interval's mean derivative (x_k - x_k-1) / h beside the regressor's mean over
  /// the same interval (a fourth-order quadrature of the samples around it), both filtered by
  /// the one discrete filter: the same linear operator on both sides of Eq. 13, exact but for
  /// the quadrature's O(h^4) (docs/identification.md).
  kIntervalMeans,
  kStateVariableFilter,  ///< the filter's derivative state of the samples held (O(h^2))
  kBackwardDifference,   ///< the paper's: reproduces its bias
};

/// Settings of the identifier.
struct IdentifierSettings {
  Theta theta_initial{};  ///< starting estimate; its magnitudes also scale the estimator
  /// The experiment gives theta_initial (a model-free law without the identifier needs none;
  /// the identifier is then never run).
  bool model_given = true;
  RlsSettings rls{};
  DerivativeMethod method = DerivativeMethod::kIntervalMeans;
  double svf_lambda_rad_per_s = 30.0;  ///< corner of the state-variable filter
  double dt_s = 1e-3;
  ValveConstants valve{};
  int monitor_every = 50;           ///< samples between condition-number evaluations
  double trusted_condition = 1e9;   ///< a row with a lower condition number is trustworthy
  long trusted_min_samples = 2000;  ///< ... once it has at least this many updates
  double resume_after_s = 0.1;      ///< healthy data this long after a fault before learning again
  /// After a gap of more than two periods (a stall of either side) the estimators wait this
  /// long: six time constants of the default filter, whose transient is then below 2 %.
  double stall_hold_s = 0.2;
  /// The rms measurement noise of each sensor channel (x1, x2, x3, x4, F_L; engineering units):
  /// the ADC's noise and its quantisation, as the controller's own card is configured. With
  /// compensate_noise (and kIntervalMeans) the estimate takes the noise the regressors carry
  /// out of the least-squares sums (Rls::theta_compensated).
  std::array<double, 5> sensor_noise_rms{};
  bool compensate_noise = true;
  /// A multi-axis rig: an identifier per actuator as well (controller/axis_identifiers.hpp),
  /// on each leg's signals found in the signal table (ControlSettings::axes).
  bool per_axis = false;
  /// A direction of a row's information less than this many times the noise's is held (its
  /// estimate is not moved by data that cannot tell it from the noise's bias).
  double min_direction_snr = 50.0;

  /// @nonrt Rejects bad settings, naming the config key.
  [[nodiscard]] Expected<void> validate() const;
};

}  // namespace hil::control
