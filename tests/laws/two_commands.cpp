// A law that writes two command signals (law interface version 2), for the tests: the valve
// current held at 0 and the single-rod FMU's spool command in metres from a P law on the
// position error. The rig saturates each at its own range and routes each to its sink. Its gain
// may come from a data file (a path key, resolved against the experiment file).
#include <array>
#include <fstream>
#include <stdexcept>
#include <string>

#include "controller/law.hpp"

namespace {

using hil::control::KeyKind;
using hil::control::LawContext;
using hil::control::LawInput;
using hil::control::LawKey;
using hil::control::SignalClaim;

constexpr std::array<LawKey, 2> kKeys = {{
    {"gain_per_s", 0.05, 0.0, 10.0, true, false, "spool metres per metre of error"},
    {"gain_file", 0.0, 0.0, 0.0, false, false, "a file holding the gain instead (one number)",
     KeyKind::kPath},
}};
constexpr std::array<const char*, 1> kSignals = {"error_m"};
constexpr SignalClaim kReads[] = {{"position", "m"}};
constexpr SignalClaim kWrites[] = {{"valve_current", "mA"}, {"spool_command", "m"}};

class TwoCommands final : public hil::control::Law {
 public:
  explicit TwoCommands(const LawContext& c) : gain_(c.values[0]) {
    const std::string file = c.texts.size() > 1 ? c.texts[1] : "";
    if (file.empty()) return;
    std::ifstream in(file);
    if (!(in >> gain_)) throw std::runtime_error("gain_file '" + file + "' holds no number");
  }
  void reset(const hil::control::LawStart&) noexcept override {}
  void retune(std::span<const double> v) noexcept override { gain_ = v[0]; }
  [[nodiscard]] std::span<const double> signals() const noexcept override { return signal_; }
  [[nodiscard]] std::span<const double> commands() const noexcept override { return commands_; }
  double step(const LawInput& in) noexcept override {
    signal_[0] = in.reference[0] - in.read[0];
    commands_ = {0.0, gain_ * signal_[0]};
    return commands_[0];
  }

 private:
  double gain_;
  std::array<double, 1> signal_{};
  std::array<double, 2> commands_{};
};

}  // namespace

HIL_EXPORT_LAW(TwoCommands, "two_commands", "valve at 0, the spool commanded in metres", kKeys,
               kSignals,
               (hil::control::LawNeeds{.reads = kReads, .writes = kWrites, .model = false}))
