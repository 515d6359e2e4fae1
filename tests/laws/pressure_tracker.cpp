// A law that tracks a reference of its own on a signal other than the position, for the tests:
// a P law on the piston-side pressure p_a towards a constant reference (a key), which it
// declares as its reference and output (LawNeeds::reference, ::output), so that the record and
// the summary's tracking figures are of p_a, not of the position.
#include <array>

#include "controller/law.hpp"

namespace {

using hil::control::LawContext;
using hil::control::LawInput;
using hil::control::LawKey;
using hil::control::SignalClaim;

constexpr std::array<LawKey, 2> kKeys = {{
    {"kp_ma_per_pa", 2e-6, 0.0, 1e-3, true, false, "valve current per pascal of error"},
    {"reference_pa", 8e6, 0.0, 2e7, true, false, "the pressure to hold"},
}};
constexpr std::array<const char*, 1> kSignals = {"reference_pa"};
constexpr SignalClaim kReads[] = {{"p_a", "Pa"}};

class PressureTracker final : public hil::control::Law {
 public:
  explicit PressureTracker(const LawContext& c) { retune(c.values); }
  void reset(const hil::control::LawStart&) noexcept override {}
  void retune(std::span<const double> v) noexcept override {
    kp_ = v[0];
    signal_[0] = v[1];
  }
  [[nodiscard]] std::span<const double> signals() const noexcept override { return signal_; }
  double step(const LawInput& in) noexcept override { return kp_ * (signal_[0] - in.read[0]); }

 private:
  double kp_ = 0.0;
  std::array<double, 1> signal_{};
};

}  // namespace

HIL_EXPORT_LAW(PressureTracker, "pressure_tracker", "P on p_a towards a reference of its own",
               kKeys, kSignals,
               (hil::control::LawNeeds{
                   .reads = kReads, .model = false, .reference = "reference_pa", .output = "p_a"}))
