#include "plant_sim/plant_simulator.hpp"

#include <algorithm>
#include <cmath>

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
  return PlantSimulator(std::move(models), std::move(times), load, period_s, substeps);
}

const CylinderModel::State& PlantSimulator::step(double valve_current_ma) noexcept {
  const double t0 = time_s();
  while (active_ < change_times_.size() && t0 >= change_times_[active_] - 1e-12) ++active_;
  const CylinderModel& m = models_[active_];
  const double h = period_s_ / substeps_;
  const auto f = [&](double t, const CylinderModel::State& x) {
    return m.derivative(x, valve_current_ma, load_.force_n(t));
  };
  for (int i = 0; i < substeps_; ++i) x_ = rk4_step(f, t0 + i * h, x_, h);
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
