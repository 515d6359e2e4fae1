// Laws that break the law contract on purpose, one per FAULT macro, for the tests: the rig
// must refuse each at start-up or catch it in the loop, with a message that names it.
#include <array>
#include <cmath>
#include <csignal>
#include <limits>
#include <stdexcept>
#include <vector>

#include "controller/law.hpp"

namespace {

using hil::control::LawContext;
using hil::control::LawInput;
using hil::control::LawKey;

constexpr std::array<LawKey, 1> kKeys = {
    {{"gain_ma_per_m", 1000.0, 0.0, 1e5, true, false, "proportional gain, mA/m"}}};
constexpr std::array<const char*, 1> kSignals = {"error_m"};

// A P law that goes wrong after fault_after_s (allocating, throwing, non-finite, crashing).
class Faulty final : public hil::control::Law {
 public:
  explicit Faulty(const LawContext& c) : gain_(c.values[0]) {
#if defined(FAULT_CTOR_THROWS)
    throw std::invalid_argument("faulty law: a period of 1 ms is not supported");
#endif
  }
#if defined(FAULT_REFUSES)
  // Refuses without an exception: a gain above the valve's authority over the stroke.
  static const char* refuse(const LawContext& c) noexcept {
    return c.values[0] > 5000.0 ? "gain_ma_per_m above 5000 saturates the valve on 2 mm" : nullptr;
  }
#endif
  void reset(const hil::control::LawStart&) noexcept override {}
  void retune(std::span<const double> v) noexcept override { gain_ = v[0]; }
  [[nodiscard]] std::span<const double> signals() const noexcept override { return signal_; }
  double step(const LawInput& in) override {
    signal_[0] = in.reference[0] - in.m.position_m;
    if (in.t_s >= kFaultAfterS) {
#if defined(FAULT_ALLOCATES)
      history_.push_back(signal_[0]);  // grows without bound: allocates in the loop
#elif defined(FAULT_THROWS)
      throw std::runtime_error("faulty law");
#elif defined(FAULT_NAN)
      return std::numeric_limits<double>::quiet_NaN();
#elif defined(FAULT_CRASHES)
      std::raise(SIGSEGV);  // what no rig can catch: its process dies (a sweep goes on)
#endif
    }
    return gain_ * signal_[0];
  }

 private:
  static constexpr double kFaultAfterS = 1.0;
  double gain_;
  std::array<double, 1> signal_{};
  std::vector<double> history_;
};

}  // namespace

#if defined(FAULT_NO_SYMBOL)
// Exports nothing under the entry point's name.
extern "C" __attribute__((visibility("default"))) int not_a_law() { return 0; }
#elif defined(FAULT_ABI)
extern "C" __attribute__((visibility("default"))) const hil::control::LawDescription*
ehs_hil_law() {
  static hil::control::LawDescription d = [] {
    hil::control::LawDescription x;
    x.abi_version = hil::control::kLawAbiVersion + 1;  // built against other headers
    x.name = "faulty";
    x.create = [](const LawContext& c) -> hil::control::Law* { return new Faulty(c); };
    x.destroy = [](hil::control::Law* l) { delete l; };
    return x;
  }();
  return &d;
}
#elif defined(FAULT_BAD_KEY)
constexpr std::array<LawKey, 1> kBadKeys = {
    {{"gain", 5.0, 10.0, 1.0, true, false, "range upside down"}}};
HIL_EXPORT_LAW(Faulty, "faulty", "a key whose range does not hold its value", kBadKeys, kSignals,
               hil::control::LawNeeds{})
#else
HIL_EXPORT_LAW(Faulty, "faulty", "a P law that goes wrong after 1 s", kKeys, kSignals,
               hil::control::LawNeeds{})
#endif
