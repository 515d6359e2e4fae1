// The MCAP recording's schemas (a ros2msg definition per signal group, its fields the columns
// with their units) and its events' JSON messages (recording/mcap_writer.hpp).
#include <cctype>
#include <cmath>
#include <cstdio>

#include "recording/mcap_format.hpp"
#include "recording/mcap_writer.hpp"

namespace hil::recording {
namespace {

std::string json_escaped(const char* text) {
  std::string out;
  for (const char* p = text; *p != '\0'; ++p) {
    const auto c = static_cast<unsigned char>(*p);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char u[8];
      std::snprintf(u, sizeof u, "\\u%04x", c);
      out += u;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}
// A field name as ROS 2's message language allows it: lower case, digits, '_', a letter first.
std::string field_name(const std::string& column) {
  std::string f;
  for (char ch : column) {
    const auto c = static_cast<unsigned char>(ch);
    f += std::isalnum(c) ? static_cast<char>(std::tolower(c)) : '_';
  }
  if (f.empty() || !std::isalpha(static_cast<unsigned char>(f[0]))) f = "f_" + f;
  return f;
}
std::string capitalized(const std::string& s) {
  std::string out;
  bool up = true;
  for (char ch : s) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) {
      up = true;
      continue;
    }
    out += up ? static_cast<char>(std::toupper(static_cast<unsigned char>(ch))) : ch;
    up = false;
  }
  return out;
}
constexpr const char* kEventSchema =
    R"({"type":"object","title":"ehs_hil event","properties":{)"
    R"("t_s":{"type":"number","description":"rig time [s]"},)"
    R"("level":{"type":"string","enum":["info","warn","error"]},)"
    R"("value":{"type":"number","description":"the event's number"},)"
    R"("text":{"type":"string"}}})";

}  // namespace

const char* McapWriter::event_schema() noexcept { return kEventSchema; }

std::string McapWriter::schema_name(const std::string& stream, const std::string& group,
                                    const std::string& suffix) {
  return "ehs_hil/msg/" + capitalized(stream) + capitalized(group) + suffix;
}

std::string McapWriter::group_definition(const RecordLayout& layout, const std::string& group) {
  std::string d = "# ehs-hil " + layout.stream + " record, signal group '" + group +
                  "' (docs/telemetry.md); units in the comments\n";
  for (const auto& c : layout.columns) {
    if (c.group != group) continue;
    d += std::string(ros2_type(c.type)) + " " + field_name(c.name);
    d += c.unit.empty() ? "\n" : "  # [" + c.unit + "]\n";
  }
  return d;
}

void McapWriter::event(double t_s, int level, double value, const char* text) {
  if (closed_) return;
  static constexpr const char* kLevels[] = {"info", "warn", "error"};
  char number[64];
  std::snprintf(number, sizeof number, "%.17g", std::isfinite(value) ? value : 0.0);
  char time[64];
  std::snprintf(time, sizeof time, "%.9f", t_s);
  const std::string json = std::string("{\"t_s\":") + time + ",\"level\":\"" +
                           kLevels[level < 0 || level > 2 ? 0 : level] + "\",\"value\":" + number +
                           ",\"text\":\"" + json_escaped(text) + "\"}";
  put_message(channels_.back(), mcap::nanoseconds(t_s), json);
}

}  // namespace hil::recording
