#pragma once
// The control-law interface: what a law is to the rig, for the built-in ones (identification,
// PID, backstepping, the adaptive loop) and for a law in a shared library of its own
// (controller.law, controller.law_library; docs/laws.md). A law computes the valve current of
// one period from what the rig gives it; the rig keeps what is not the law's: the sensor guard,
// the safe state and safe start, saturation, the identifier, the wire and telemetry.
//
// A library exports one C function, ehs_hil_law(), returning its LawDescription (the macro
// HIL_EXPORT_LAW writes it). The description carries kLawAbiVersion and the sizes of the
// structs below as they were when the law was compiled; the rig refuses a library whose figures
// differ from its own.
//
// Version 2: a law names the signals of the experiment's signal table it reads and writes
// (LawNeeds::reads, ::writes, with their units); the rig resolves them at set-up and hands the
// values in declared order (LawInput::read). A law that names none reads the paper's five
// sensors and writes the valve current (kPaperReads, kPaperWrites), as every version-1 law did:
// its source builds unchanged against these headers; a version-1 binary is refused with a
// message that says to rebuild it.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <iterator>
#include <span>

#include "controller/measurement.hpp"
#include "controller/reference.hpp"
#include "core/theta.hpp"

namespace hil::control {

/// Raised whenever a struct below or Law's virtual functions change.
inline constexpr std::uint32_t kLawAbiVersion = 2;
inline constexpr int kMaxLawKeys = 32;
inline constexpr int kMaxLawSignals = 8;
inline constexpr int kMaxLawReads = 32;  ///< the wire's sensor channels
inline constexpr int kMaxLawWrites = 8;  ///< the wire's command channels

/// Which law produced the output of a period (controller.csv's phase column).
enum class Phase : std::uint8_t { kIdentify, kPid, kBackstepping, kSafe, kLaw };
/// The phases' names by number: the one table behind every place a phase is shown (the
/// build writes it into names.json for the scripts, the tests and the page).
inline constexpr const char* kPhaseNames[] = {"identify", "pid", "backstepping", "safe", "law"};
static_assert(std::size(kPhaseNames) == static_cast<std::size_t>(Phase::kLaw) + 1);

/// What a key holds.
enum class KeyKind : std::uint8_t {
  kNumber,  ///< a number in [min, max] (LawContext::values)
  kText,    ///< a string (LawContext::texts)
  kPath,    ///< a file's path, relative to the experiment file that gives it; the law gets it
            ///< resolved (LawContext::texts), and reads the file at set-up if it wants it
};

/// A setting the law declares: a number read from [controller.<law name>] by the rig's loader,
/// range-checked there (file:line:key in the error), settable by --set and, if live, by the
/// console and [[schedule]] while the rig runs; or a string (kind kText, kPath), set before
/// the run only.
struct LawKey {
  const char* name;                 ///< e.g. "lambda_per_s": a TOML key, units in the name
  double initial;                   ///< the value when the file does not set it
  double min, max;                  ///< inclusive range
  bool live;                        ///< may change while the rig runs (Law::retune)
  bool integer;                     ///< must be a whole number
  const char* help;                 ///< one line, for the console and the docs
  KeyKind kind = KeyKind::kNumber;  ///< a string key's initial is "" (initial, min, max unused)
};

/// A signal of the experiment's signal table ([[signals]]) that a law reads or writes, by
/// name, with the unit it expects: the rig refuses a table without it or with another unit.
struct SignalClaim {
  const char* name;  ///< e.g. "p_a"
  const char* unit;  ///< e.g. "Pa"; compared with the table's as written ("": any, the table's)
};

/// The paper's five sensors, in Measurement's order, and its one command: what a law that
/// names no signals reads and writes (every version-1 law).
inline constexpr SignalClaim kPaperReads[] = {{"position", "m"},
                                              {"velocity", "m/s"},
                                              {"load_pressure", "Pa"},
                                              {"spool_position", "m"},
                                              {"load_force", "N"}};
inline constexpr SignalClaim kPaperWrites[] = {{"valve_current", "mA"}};

/// What the law asks of the rig.
struct LawNeeds {
  bool live_theta = false;  ///< the identifier runs; LawInput::theta is its live estimate
  bool prediction = false;  ///< LawInput::predicted: the state at the instant the command acts
  /// The sensor signals read (LawInput::read, in this order) and the command signals written
  /// (step()'s return, then commands()); empty: the paper's (kPaperReads, kPaperWrites).
  std::span<const SignalClaim> reads{};
  std::span<const SignalClaim> writes{};
  /// The law uses the hydraulic model theta (LawContext::theta_initial, LawInput::theta): the
  /// experiment must give controller.theta_initial. A model-free law sets it false.
  bool model = true;
  /// What the law tracks, for the record (x_d_m, error_measured_m) and the summary's tracking
  /// figures: `reference` names one of its own signals (Law::signals) that holds its
  /// reference (nullptr: the rig's reference generator's x_d), `output` the sensor signal it
  /// reads that should follow it (nullptr: position).
  const char* reference = nullptr;
  const char* output = nullptr;
};

/// @rt The signals a law reads and writes, the paper's where it names none.
[[nodiscard]] inline std::span<const SignalClaim> reads_of(const LawNeeds& n) noexcept {
  return n.reads.empty() ? std::span<const SignalClaim>(kPaperReads) : n.reads;
}
[[nodiscard]] inline std::span<const SignalClaim> writes_of(const LawNeeds& n) noexcept {
  return n.writes.empty() ? std::span<const SignalClaim>(kPaperWrites) : n.writes;
}

/// A command signal's range: the rig saturates each write into it.
struct SignalRange {
  double min = 0.0, max = 0.0;
};

/// Known before the first step.
struct LawContext {
  double dt_s = 1e-3;              ///< the controller's period
  double u_limit_ma = 10.0;        ///< the rig saturates the command here
  ValveConstants valve{};          ///< the valve constants the controller is given
  Theta theta_initial{};           ///< the configured model (controller.theta_initial)
  std::span<const double> values;  ///< the law's keys, in declared order, validated
  /// Each declared write's range (the table's span; the valve current's +-u_limit_ma).
  std::span<const SignalRange> write_range;
  /// Per key, in declared order: a string key's value ("" for a number key), valid while the
  /// law is made (copy what is kept).
  std::span<const char* const> texts;
};

/// One period's input. Everything here is what the controller computer knows.
struct LawInput {
  double t_s = 0.0;         ///< own clock, this sample instant
  Measurement m{};          ///< the measurement the sensor guard let through (all finite)
  Derivatives reference{};  ///< x_d and its first four derivatives at t_s
  /// x_d and its derivatives at the instant the command acts on the plant, and the state
  /// predicted there (LawNeeds::prediction; else m) from m with the model theta, the command
  /// in force held. ahead_s: how far ahead of the measured instant (0: no timing compensation,
  /// reference_ahead is reference and predicted is m).
  Derivatives reference_ahead{};
  Measurement predicted{};
  double ahead_s = 0.0;
  const Theta* theta = nullptr;  ///< the live estimate (LawNeeds::live_theta), else theta_initial
  bool theta_trusted = false;    ///< the identifier's excitation monitor trusts it
  double load_force_rate_n_per_s = 0.0;  ///< dF_L/dt, filtered
  double u_prev_ma = 0.0;                ///< the command in force (the last one written)
  /// The declared reads' values (LawNeeds::reads, or the paper's five), in declared order,
  /// in the table's units, as the sensor guard let them through (all finite).
  std::span<const double> read;
};

/// Where a (re)start begins.
struct LawStart {
  double t_s = 0.0;
  double u_ma = 0.0;  ///< the command in force
  /// Take the command in force on (a switch between laws, a live change): the first output
  /// should continue it. False at the start of a run and after the safe state.
  bool bumpless = false;
};

/// A law. step() and retune() are @rt: no allocation, no locks, no I/O; a law that throws or
/// returns a non-finite current puts the controller in its safe state.
class Law {
 public:
  virtual ~Law() = default;
  /// @rt Restart from `from`.
  virtual void reset(const LawStart& from) noexcept = 0;
  /// @rt The first declared write for this period: the valve current in mA for a law that
  /// names no writes (the rig saturates each write into LawContext::write_range).
  virtual double step(const LawInput& in) = 0;
  /// @rt A law that declares more than one write: all of them after the last step, in
  /// declared order (its [0] is step()'s return). Unused for a single write.
  [[nodiscard]] virtual std::span<const double> commands() const noexcept { return {}; }
  /// @rt New values of the live keys (all keys, in declared order) from the next step on.
  virtual void retune(std::span<const double> values) noexcept { (void)values; }
  /// @rt The law's own signals of the last step, named by LawDescription::signal_names
  /// (at most kMaxLawSignals): CSV columns law_<name>.
  [[nodiscard]] virtual std::span<const double> signals() const noexcept { return {}; }
  /// @rt Which phase the last step was (a law of its own: kLaw).
  [[nodiscard]] virtual Phase phase() const noexcept { return Phase::kLaw; }
};

/// A law as a library (or the rig) describes it.
struct LawDescription {
  std::uint32_t abi_version = kLawAbiVersion;
  std::uint32_t input_size = sizeof(LawInput);
  std::uint32_t context_size = sizeof(LawContext);
  std::uint32_t key_size = sizeof(LawKey);
  const char* name = "";     ///< controller.law names it
  const char* summary = "";  ///< one line
  std::span<const LawKey> keys;
  std::span<const char* const> signal_names;
  LawNeeds needs{};
  /// Makes the law (set-up, may allocate); nullptr if it cannot.
  Law* (*create)(const LawContext&) = nullptr;
  void (*destroy)(Law*) = nullptr;
};

/// The symbol a law library exports.
inline constexpr const char* kLawEntryPoint = "ehs_hil_law";
/// The optional symbol that gives the reason a create() returned nullptr (HIL_EXPORT_LAW
/// writes it); a library without it refuses without a reason.
inline constexpr const char* kLawRefusalEntryPoint = "ehs_hil_law_refusal";
using LawRefusalEntryPoint = const char* (*)();
using LawEntryPoint = const LawDescription* (*)();

namespace detail {
/// T::refuse(c) where T declares it, else nullptr (HIL_EXPORT_LAW).
template <typename T>
const char* refusal_of(const LawContext& c) noexcept {
  if constexpr (requires { T::refuse(c); }) {
    return T::refuse(c);
  } else {
    return nullptr;
  }
}
}  // namespace detail

}  // namespace hil::control

/// Exports a law class T (constructible from const LawContext&) with its description fields
/// (name, summary, keys, signal names, needs), e.g.
///   HIL_EXPORT_LAW(SlidingMode, "sliding_mode", "...", kKeys, kSignals, {})
/// A law refuses to be made in either of two ways, and create() then returns nullptr with the
/// reason kept for the rig (ehs_hil_law_refusal(), which the controller prints):
///   - T has `static const char* refuse(const LawContext&) noexcept` returning a reason (nullptr:
///     it can be made), asked before the constructor;
///   - T's constructor throws; the exception does not cross into the rig.
#define HIL_EXPORT_LAW(T, NAME, SUMMARY, KEYS, SIGNALS, NEEDS)                            \
  namespace {                                                                             \
  char hil_law_refusal_text[256] = "";                                                    \
  ::hil::control::Law* hil_law_refused(const char* why) noexcept {                        \
    std::snprintf(hil_law_refusal_text, sizeof hil_law_refusal_text, "%s",                \
                  why != nullptr ? why : "refused");                                      \
    return nullptr;                                                                       \
  }                                                                                       \
  }                                                                                       \
  extern "C" __attribute__((visibility("default"))) const char* ehs_hil_law_refusal() {   \
    return hil_law_refusal_text;                                                          \
  }                                                                                       \
  extern "C" __attribute__((visibility("default"))) const ::hil::control::LawDescription* \
  ehs_hil_law() {                                                                         \
    static const ::hil::control::LawDescription d = [] {                                  \
      ::hil::control::LawDescription x;                                                   \
      x.name = NAME;                                                                      \
      x.summary = SUMMARY;                                                                \
      x.keys = KEYS;                                                                      \
      x.signal_names = SIGNALS;                                                           \
      x.needs = NEEDS;                                                                    \
      x.create = [](const ::hil::control::LawContext& c) -> ::hil::control::Law* {        \
        hil_law_refusal_text[0] = '\0';                                                   \
        if (const char* why = ::hil::control::detail::refusal_of<T>(c)) {                 \
          return hil_law_refused(why);                                                    \
        }                                                                                 \
        try {                                                                             \
          return new T(c);                                                                \
        } catch (const std::exception& e) {                                               \
          return hil_law_refused(e.what());                                               \
        } catch (...) {                                                                   \
          return hil_law_refused("its constructor threw");                                \
        }                                                                                 \
      };                                                                                  \
      x.destroy = [](::hil::control::Law* l) { delete l; };                               \
      return x;                                                                           \
    }();                                                                                  \
    return &d;                                                                            \
  }
