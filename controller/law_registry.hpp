#pragma once
// The laws a run holds, and the rig's own laws described the way a library describes a law of
// its own (controller/law.hpp): their names, keys and needs in one registry, which the loader,
// --set, the console, [[schedule]] and the page serve like any law's keys. A gain is named once,
// in its law's key table (controller/builtin_laws.cpp).
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "controller/law.hpp"
#include "core/expected.hpp"

namespace hil::control {

/// Which law runs: one of the rig's own, or the law of its own (a library's, or the FMU law).
/// Also the law's slot in a LawValueTable.
enum class ControlMode : std::uint8_t {
  kIdentify,      ///< open loop: u = excitation(t), RLS running
  kPid,           ///< PID on the reference
  kBackstepping,  ///< backstepping with theta fixed at controller.theta_initial
  kAdaptive,      ///< RLS + backstepping with the live estimate, PID until trusted
  kExternal,      ///< a law of its own (controller.law, controller.law_library)
};
inline constexpr std::size_t kLawSlots = 5;
[[nodiscard]] constexpr std::size_t slot_of(ControlMode m) noexcept {
  return static_cast<std::size_t>(m);
}

/// One law's key values, in its declared order.
using LawValues = std::array<double, kMaxLawKeys>;
/// Every law's key values a run holds, by slot (ControlMode).
using LawValueTable = std::array<LawValues, kLawSlots>;

/// The rig's own laws, indexed by their ControlMode (kIdentify..kAdaptive). Their create is
/// nullptr: the rig makes them (make_builtin_laws), for they also take the rig's own signals
/// (the excitation, the probe) and share laws (the adaptive loop runs the PID and backstepping).
[[nodiscard]] std::span<const LawDescription> builtin_laws() noexcept;
/// The description of the law in slot m (the law of its own's: `own`, may be nullptr).
[[nodiscard]] const LawDescription* law_in_slot(ControlMode m, const LawDescription* own) noexcept;
/// The laws a run holds, by slot: the rig's own, and `own` (may be nullptr) in kExternal's.
[[nodiscard]] std::array<const LawDescription*, kLawSlots> held_laws(
    const LawDescription* own) noexcept;
/// The rig's own law named `name`, if it is one.
[[nodiscard]] bool builtin_mode(std::string_view name, ControlMode& mode) noexcept;
/// "identify, pid, backstepping, adaptive": for messages.
[[nodiscard]] std::string builtin_law_list();
/// Whether the law of slot m runs with the values of slot of (its own, or a law it runs).
[[nodiscard]] bool uses_values_of(ControlMode m, ControlMode of) noexcept;

/// The keys' initial values of d.
[[nodiscard]] LawValues initial_values(const LawDescription& d) noexcept;
/// The rig's own laws' initial values (the slot of a law of its own: zeros).
[[nodiscard]] LawValueTable initial_law_values() noexcept;
/// The index of key `name` in d, or -1.
[[nodiscard]] int key_index(const LawDescription& d, std::string_view name) noexcept;
/// Whether v suits key k (its range; a whole number where it must be one); else why not.
[[nodiscard]] Expected<void> check_key_value(const LawKey& k, double v);
/// The value of key `key` of the law named `law` in t (`own`: the law of its own the run
/// holds); NaN if the run holds no such key.
[[nodiscard]] double law_value(const LawValueTable& t, std::string_view law, std::string_view key,
                               const LawDescription* own = nullptr) noexcept;
/// A key's name without its trailing digits ("k" of "k3"; "" for a name without them).
[[nodiscard]] std::string key_array_base(std::string_view name);
/// The keys named base1..baseN (N >= 2, consecutive from 1) of d, written together as one
/// array `base` (backstepping's k = [k1, k2, k3, k4]): the index of base1, and N through n;
/// -1 if d has no such keys.
[[nodiscard]] int array_keys(const LawDescription& d, std::string_view base, int& n) noexcept;

}  // namespace hil::control
