#include "recording/record_layout.hpp"

#include <algorithm>
#include <sstream>

namespace hil::recording {

const char* ros2_type(ColumnType t) noexcept {
  switch (t) {
    case ColumnType::kInt64:
      return "int64";
    case ColumnType::kUint64:
      return "uint64";
    case ColumnType::kFloat64:
      break;
  }
  return "float64";
}

std::vector<std::string> RecordLayout::groups() const {
  std::vector<std::string> g;
  for (const auto& c : columns) {
    if (std::find(g.begin(), g.end(), c.group) == g.end()) g.push_back(c.group);
  }
  return g;
}

std::string unit_from_name(const std::string& name) {
  // Longest suffix first: x2_m_s is a velocity, not seconds.
  static const std::pair<const char*, const char*> kSuffixes[] = {
      {"_m_s2", "m/s^2"}, {"_m_s", "m/s"}, {"_us", "us"}, {"_ns", "ns"}, {"_ma", "mA"},
      {"_pa", "Pa"},      {"_n", "N"},     {"_m", "m"},   {"_s", "s"}};
  for (const auto& [suffix, unit] : kSuffixes) {
    const std::string s = suffix;
    if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) {
      return unit;
    }
  }
  return "";
}

Expected<RecordLayout> make_layout(const std::string& stream, const std::string& header,
                                   const std::vector<ColumnType>& leading_types,
                                   const std::function<std::string(const std::string&)>& unit_of,
                                   const std::function<std::string(const std::string&)>& group_of) {
  RecordLayout layout;
  layout.stream = stream;
  std::stringstream ss(header);
  for (std::string name; std::getline(ss, name, ',');) {
    Column c;
    c.name = name;
    c.unit = unit_of ? unit_of(name) : "";
    if (c.unit.empty()) c.unit = unit_from_name(name);
    c.group = group_of(name);
    const std::size_t i = layout.columns.size();
    c.type = i < leading_types.size() ? leading_types[i] : ColumnType::kFloat64;
    if (name == "t_s") layout.time_column = static_cast<int>(i);
    layout.columns.push_back(std::move(c));
  }
  if (layout.columns.size() > kMaxColumns) {
    return fail("recording of " + stream + ": " + std::to_string(layout.columns.size()) +
                " columns, at most " + std::to_string(kMaxColumns));
  }
  if (layout.time_column < 0) return fail("recording of " + stream + ": no column t_s");
  return layout;
}

}  // namespace hil::recording
