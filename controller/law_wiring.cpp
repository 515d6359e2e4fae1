#include "controller/law_wiring.hpp"

#include <cstring>

namespace hil::control {
namespace {

std::string text_of(const char* s) { return s == nullptr ? std::string("(null)") : s; }

std::string names_of(std::span<const TableSignal> list) {
  std::string out;
  for (const auto& s : list) out += (out.empty() ? "" : ", ") + s.name + " [" + s.unit + "]";
  return out.empty() ? "none" : out;
}

// The table's index of claim c, or a refusal naming law, claim and table.
Expected<std::size_t> find(const LawDescription& d, const SignalClaim& c, const char* direction,
                           std::span<const TableSignal> list) {
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (list[i].name != c.name) continue;
    if (*c.unit != '\0' && list[i].unit != c.unit) {  // "": the table's unit, whatever it is
      return Error{"law '" + text_of(d.name) + "' " + direction + " '" + c.name + "' in [" +
                       c.unit + "]; the signal table's '" + c.name + "' is in [" + list[i].unit +
                       "]",
                   false, "signals"};
    }
    return i;
  }
  const std::string unit = *c.unit != '\0' ? std::string(" [") + c.unit + "]" : std::string();
  return Error{"law '" + text_of(d.name) + "' " + direction + " '" + c.name + "'" + unit +
                   ", which the signal table does not have (its " +
                   (std::strcmp(direction, "reads sensor") == 0 ? "sensors" : "commands") + ": " +
                   names_of(list) + ")",
               false, "signals"};
}

Expected<void> check_list(const LawDescription& d, std::span<const SignalClaim> list,
                          const char* what, int most) {
  const std::string law = "law '" + text_of(d.name) + "'";
  if (list.size() > static_cast<std::size_t>(most) || (list.data() == nullptr && !list.empty())) {
    return Error{law + " declares " + std::to_string(list.size()) + " " + what + " (at most " +
                     std::to_string(most) + ")",
                 false, "controller.law_library"};
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    const SignalClaim& c = list[i];
    const bool named =
        c.name != nullptr && *c.name != '\0' && std::strlen(c.name) <= 40 &&
        std::strspn(c.name, "abcdefghijklmnopqrstuvwxyz0123456789_") == std::strlen(c.name);
    if (!named) {
      return Error{law + " " + what + " " + std::to_string(i) + ": '" + text_of(c.name) +
                       "' is not a lower-case signal name",
                   false, "controller.law_library"};
    }
    if (c.unit == nullptr || std::strlen(c.unit) > 40) {
      return Error{law + " " + what + " '" + c.name + "' has no unit", false,
                   "controller.law_library"};
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (std::strcmp(list[j].name, c.name) == 0) {
        return Error{law + " " + what + " '" + c.name + "' declared twice", false,
                     "controller.law_library"};
      }
    }
  }
  return {};
}

}  // namespace

Expected<void> check_claims(const LawDescription& d) {
  if (auto ok = check_list(d, d.needs.reads, "reads", kMaxLawReads); !ok) return ok;
  return check_list(d, d.needs.writes, "writes", kMaxLawWrites);
}

Expected<LawWiring> wire_law(const LawDescription& d, std::span<const TableSignal> sensors,
                             std::span<const TableSignal> commands, double u_limit_ma) {
  if (auto ok = check_claims(d); !ok) return ok.error();
  LawWiring w;
  for (const SignalClaim& c : reads_of(d.needs)) {
    auto i = find(d, c, "reads sensor", sensors);
    if (!i) return i.error();
    w.reads[w.read_count++] = static_cast<std::uint8_t>(*i);
  }
  for (const SignalClaim& c : writes_of(d.needs)) {
    auto i = find(d, c, "writes command", commands);
    if (!i) return i.error();
    // The valve current saturates at controller.u_limit_ma (inside its span, checked by the
    // loader); another command at its span.
    const TableSignal& t = commands[*i];
    w.range[w.write_count] = std::strcmp(c.name, kPaperWrites[0].name) == 0
                                 ? SignalRange{-u_limit_ma, u_limit_ma}
                                 : SignalRange{t.min, t.max};
    w.writes[w.write_count++] = static_cast<std::uint8_t>(*i);
  }
  w.resolved = true;
  return w;
}

}  // namespace hil::control
