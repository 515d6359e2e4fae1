#include "plant_sim/plant_simulator.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

#include "plant_sim/rk4.hpp"

namespace hil::plant {

PlantSimulator::PlantSimulator(std::vector<CylinderModel> models, std::vector<double> change_times,
                               const LoadProfile& load, double period_s, int substeps)
    : models_(std::move(models)),
      change_times_(std::move(change_times)),
      load_(load),
      period_s_(period_s),
      substeps_(substeps),
      x_(models_.front().equilibrium(load.force_n(0.0))) {}

Expected<PlantSimulator> PlantSimulator::create(const CylinderSettings& params,
                                                const LimitSettings& limits,
                                                const LoadProfile& load,
                                                const std::vector<ParameterChange>& changes,
                                                double period_s, int substeps) {
  if (!(period_s > 0.0) || !std::isfinite(period_s)) return fail("period_s must be > 0");
  if (substeps < 1 || substeps > 1000) return fail("plant.substeps must be in [1, 1000]");
  if (changes.size() > kMaxChanges) {
    return fail("plant.changes: at most " + std::to_string(kMaxChanges) + " scheduled changes");
  }
  auto sorted = changes;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const auto& a, const auto& b) { return a.time_s < b.time_s; });
  std::vector<CylinderModel> models;
  std::vector<double> times;
  auto first = CylinderModel::create(params, limits);
  if (!first) return first.error();
  models.push_back(*first);
  CylinderSettings p = params;
  for (const auto& c : sorted) {
    if (!(c.time_s >= 0.0) || !(c.factor > 0.0)) {
      return fail("plant.changes: '" + c.parameter + "' needs time_s >= 0 and factor > 0");
    }
    if (auto ok = p.scale(c.parameter, c.factor); !ok) {
      return fail("plant.changes: " + ok.error().message);
    }
    auto m = CylinderModel::create(p, limits);
    if (!m) return m.error();
    models.push_back(*m);
    times.push_back(c.time_s);
  }
  // RK4 outside its stability region grows the fastest mode by |R(h lambda)| a substep, until
  // the state overflows (docs/benchmarks.md). Refuse such a step before the loop.
  for (std::size_t i = 0; i < models.size(); ++i) {
    const int needed = stable_substeps(models[i], load.force_n(0.0), period_s);
    if (needed == 0 || substeps < needed) {
      const std::string which =
          i == 0 ? "the plant" : "the plant after scheduled change " + std::to_string(i);
      Error e = fail("plant.substeps = " + std::to_string(substeps) + ": RK4 at " +
                     std::to_string(period_s / substeps) +
                     " s a substep is outside its stability "
                     "region for " +
                     which + " (its fastest mode linearised at equilibrium); " +
                     (needed == 0 ? std::string("no value up to 1000 is stable")
                                  : "the smallest stable value is " + std::to_string(needed)));
      e.key = "plant.substeps";
      return e;
    }
  }
  return PlantSimulator(std::move(models), std::move(times), load, period_s, substeps);
}

int PlantSimulator::stable_substeps(const CylinderModel& model, double load_force_n,
                                    double period_s) {
  // The Jacobian by central differences, each step scaled to its state's magnitude.
  const CylinderModel::State x0 = model.equilibrium(load_force_n);
  const double scale[4] = {1e-3, 1e-3, model.params().supply_pressure_pa * 1e-3, 1e-6};
  Eigen::Matrix4d jac;
  for (int j = 0; j < 4; ++j) {
    const double d = 1e-4 * scale[j];
    CylinderModel::State up = x0, down = x0;
    up[j] += d;
    down[j] -= d;
    jac.col(j) =
        (model.derivative(up, 0.0, load_force_n) - model.derivative(down, 0.0, load_force_n)) /
        (2.0 * d);
  }
  const Eigen::Vector4cd lambda = Eigen::EigenSolver<Eigen::Matrix4d>(jac).eigenvalues();
  const auto stable = [&](int n) {
    const double h = period_s / n;
    for (int i = 0; i < 4; ++i) {
      const std::complex<double> z = h * lambda[i];
      const std::complex<double> r = 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)));
      if (std::abs(r) > 1.0 + 1e-12) return false;
    }
    return true;
  };
  for (int n = 1; n <= 1000; ++n) {
    if (stable(n)) return n;
  }
  return 0;
}

const CylinderModel::State& PlantSimulator::step(double valve_current_ma) noexcept {
  const double t0 = time_s();
  while (active_ < change_times_.size() && t0 >= change_times_[active_] - 1e-12) ++active_;
  const CylinderModel& m = models_[active_];
  const double h = period_s_ / substeps_;
  const auto f = [&](double t, const CylinderModel::State& x) {
    return m.derivative(x, valve_current_ma, load_.force_n(t));
  };
  if (diverged_) return x_;
  CylinderModel::State x = x_;
  for (int i = 0; i < substeps_; ++i) x = rk4_step(f, t0 + i * h, x, h);
  const double ps = m.params().supply_pressure_pa;
  if (!x.allFinite() || std::abs(x[2]) > kDivergedPressureFactor * ps) {
    diverged_ = true;  // x_ keeps the last sane state
    return x_;
  }
  x_ = x;
  ++steps_;
  observe();
  return x_;
}

void PlantSimulator::observe() noexcept {
  ++validity_.samples;
  const double ps = model().params().supply_pressure_pa;
  const double p = std::abs(x_[2]);
  if (p > ps) {
    ++validity_.overpressure_samples;
    validity_.overpressure_time_s += period_s_;
    if (validity_.first_overpressure_s < 0.0) validity_.first_overpressure_s = time_s();
  }
  validity_.peak_abs_position_m = std::max(validity_.peak_abs_position_m, std::abs(x_[0]));
  validity_.peak_abs_load_pressure_pa = std::max(validity_.peak_abs_load_pressure_pa, p);
}

}  // namespace hil::plant
