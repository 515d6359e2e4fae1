#pragma once
// A law's signals on the wire: the sensor and command signals a law names (LawNeeds::reads,
// ::writes; the paper's when it names none) found in the experiment's signal table by name
// and unit, once at set-up, so that the loop hands the law its values by index.
#include <array>
#include <cstdint>
#include <span>
#include <string>

#include "controller/law.hpp"
#include "core/expected.hpp"

namespace hil::control {

/// A signal of the experiment's table as the controller's loader hands it over.
struct TableSignal {
  std::string name;
  std::string unit;
  double min = 0.0, max = 0.0;  ///< its span
};

/// Where a law's declared signals are: the wire's channel of each.
struct LawWiring {
  bool resolved = false;  ///< false: not resolved against a table (the paper's, as Measurement)
  std::array<std::uint8_t, kMaxLawReads> reads{};  ///< sensor channel of each declared read
  std::uint8_t read_count = 0;
  std::array<std::uint8_t, kMaxLawWrites> writes{};  ///< command channel of each declared write
  std::uint8_t write_count = 0;
  /// Each write's saturation: the valve current's +-u_limit_ma, another signal's span.
  std::array<SignalRange, kMaxLawWrites> range{};
};

/// @nonrt Resolves law d's signals against the table's sensors and commands. A refusal names
/// the law, the signal, its unit and what the table has.
[[nodiscard]] Expected<LawWiring> wire_law(const LawDescription& d,
                                           std::span<const TableSignal> sensors,
                                           std::span<const TableSignal> commands,
                                           double u_limit_ma);

/// @nonrt Checks a law's declared signals (check_description does): names are identifiers,
/// units given, none twice, at most kMaxLawReads reads and kMaxLawWrites writes.
[[nodiscard]] Expected<void> check_claims(const LawDescription& d);

}  // namespace hil::control
