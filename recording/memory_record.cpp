#include "recording/memory_record.hpp"

#include <cstring>

namespace hil::recording {

void MemoryRecord::record(const std::uint64_t* words) {
  for (std::size_t i = 0; i < layout_.columns.size(); ++i) {
    switch (layout_.columns[i].type) {
      case ColumnType::kFloat64: {
        double v;
        std::memcpy(&v, &words[i], sizeof v);
        values_.push_back(v);
        break;
      }
      case ColumnType::kInt64:
        values_.push_back(static_cast<double>(static_cast<std::int64_t>(words[i])));
        break;
      case ColumnType::kUint64:
        values_.push_back(static_cast<double>(words[i]));
        break;
    }
  }
}

}  // namespace hil::recording
