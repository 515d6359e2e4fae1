#pragma once
// What a recording knows of a record stream beyond the CSV's header: each column's type, unit
// and signal group, so that a file opened in another tool keeps the rig's meaning. The writers
// (MCAP, HDF5) take a record as one 8-byte word per column: a double's bits or an integer.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/expected.hpp"

namespace hil::recording {

enum class ColumnType : std::uint8_t { kFloat64, kInt64, kUint64 };

/// The name of a type as ROS 2's message language spells it.
const char* ros2_type(ColumnType t) noexcept;

struct Column {
  std::string name;
  std::string unit;   ///< "" where none (a count, a flag, a lumped parameter)
  std::string group;  ///< the signal group: the MCAP channel it goes on
  ColumnType type = ColumnType::kFloat64;
};

/// One record stream ("plant", "controller") and its columns, in the CSV's order.
struct RecordLayout {
  std::string stream;
  std::vector<Column> columns;
  int time_column = -1;  ///< t_s: the messages' log time

  /// The groups in order of their first column.
  [[nodiscard]] std::vector<std::string> groups() const;
};

/// Up to this many columns a record (the controller's 38 and its law's, sensors', commands').
inline constexpr std::size_t kMaxColumns = 128;

/// One record as words, column by column.
struct RecordWords {
  std::uint32_t count = 0;
  std::array<std::uint64_t, kMaxColumns> word{};
};

/// A column's unit from the rig's naming (docs/telemetry.md): x1_m [m], x2_m_s [m/s],
/// x3_pa [Pa], load_force_n [N], u_ma [mA], *_us, *_ns, *_s; "" for none.
std::string unit_from_name(const std::string& name);

/// @nonrt Builds a stream's layout from its CSV header, the types of its leading columns (the
/// rest are doubles: the law's signals, the table's sensors and commands), units by name
/// unless `unit_of` gives one, and each column's group. An error names the stream when the
/// header has more than kMaxColumns columns or no t_s.
Expected<RecordLayout> make_layout(const std::string& stream, const std::string& header,
                                   const std::vector<ColumnType>& leading_types,
                                   const std::function<std::string(const std::string&)>& unit_of,
                                   const std::function<std::string(const std::string&)>& group_of);

/// A file kept beside the messages: the resolved configuration, the run's summary.
struct Attachment {
  std::string key;   ///< what it is: "config", "summary" (an HDF5 file's dataset)
  std::string name;  ///< its file's name (an MCAP file's attachment)
  std::string media_type;
  std::string data;
};

/// A recording format's writer, fed by the recorder's non-real-time drain.
class RecordSink {
 public:
  virtual ~RecordSink() = default;
  /// One record, `layout.columns.size()` words.
  virtual void record(const std::uint64_t* words) = 0;
  /// One event of the loop (level 0 info, 1 warn, 2 error).
  virtual void event(double t_s, int level, double value, const char* text) = 0;
  /// The end of a drain: what is complete may go to the file now.
  virtual void flush() = 0;
  /// @nonrt Writes what is left, the attachments and the index, and closes; idempotent.
  virtual Expected<void> close(const std::vector<Attachment>& attachments) = 0;
  [[nodiscard]] virtual const std::string& path() const = 0;
};

}  // namespace hil::recording
