#pragma once
// Finding a law by name: one of the rig's own, or one in a shared library (controller.law,
// controller.law_library). A library is untrusted: its file, its entry point, its ABI figures
// and every field of its description are checked before anything of it is used, and each
// refusal names what was wrong. Libraries stay loaded for the life of the process.
#include <string>
#include <vector>

#include "controller/law.hpp"
#include "core/expected.hpp"

namespace hil::control {

/// Section names under [controller] that a law of its own may not take (the rig's own laws'
/// among them).
[[nodiscard]] bool is_reserved_law_name(const std::string& name);

/// @nonrt The library file for law `name`: `library` if given (relative to base_dir when not
/// absolute), else lib<name>.so in the rig's own laws folder (lib/ehs_hil/laws beside the
/// executable's bin/ folder, built and installed alike).
[[nodiscard]] std::string law_library_path(const std::string& name, const std::string& library,
                                           const std::string& base_dir);
/// @nonrt The rig's own laws folder.
[[nodiscard]] std::string own_laws_dir();

/// @nonrt Loads the library at path (once per path) and returns its description of law
/// `name`, checked: the ABI figures, the name, the keys (at most kMaxLawKeys, each named, with
/// a finite range holding its initial value) and the signals (at most kMaxLawSignals).
[[nodiscard]] Expected<const LawDescription*> load_law(const std::string& name,
                                                       const std::string& path);

/// @nonrt Why the library of description d refused to make its law (its create() returned
/// nullptr): the text its ehs_hil_law_refusal() gives, or "" if it has none.
[[nodiscard]] std::string law_refusal(const LawDescription& d);

/// @nonrt Checks a description (load_law does; also for a law linked in).
[[nodiscard]] Expected<void> check_description(const LawDescription& d, const std::string& where);

}  // namespace hil::control
