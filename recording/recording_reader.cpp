#include "recording/recording_reader.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <zstd.h>

#include "recording/mcap_format.hpp"

namespace hil::recording {
namespace {

std::string extension(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? "" : path.substr(dot + 1);
}

// Little-endian fields read from a byte range; every read is bounds-checked (ok() false after
// one past the end, and every later read gives 0).
class Cursor {
 public:
  Cursor(const char* p, std::size_t n) : p_(p), n_(n) {}
  template <typename Int>
  Int get() {
    if (!take(sizeof(Int))) return 0;
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(Int); ++i) {
      v |= static_cast<std::uint64_t>(static_cast<unsigned char>(p_[at_ - sizeof(Int) + i]))
           << (8 * i);
    }
    return static_cast<Int>(v);
  }
  std::string string() {
    const auto n = get<std::uint32_t>();
    return bytes(n);
  }
  std::string bytes(std::uint64_t n) {
    if (!take(n)) return {};
    return std::string(p_ + at_ - n, n);
  }
  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] std::size_t at() const { return at_; }
  [[nodiscard]] std::size_t left() const { return n_ - at_; }

 private:
  bool take(std::uint64_t n) {
    if (!ok_ || n > n_ - at_) {
      ok_ = false;
      return false;
    }
    at_ += n;
    return true;
  }
  const char* p_;
  std::size_t n_, at_ = 0;
  bool ok_ = true;
};

struct McapField {
  std::string name, type;
};
struct McapChannel {
  std::vector<McapField> fields;  // empty: not one of the rig's CDR channels
  std::vector<int> column;        // the field's column in the result
};

// The fields of a ros2msg definition the rig writes: "<type> <name>  # [unit]" lines.
std::vector<McapField> ros2_fields(const std::string& definition) {
  std::vector<McapField> fields;
  std::stringstream ss(definition);
  for (std::string line; std::getline(ss, line);) {
    std::stringstream ls(line);
    McapField f;
    if (!(ls >> f.type >> f.name) || f.type[0] == '#') continue;
    if (f.type != "float64" && f.type != "int64" && f.type != "uint64") return {};  // not ours
    fields.push_back(f);
  }
  return fields;
}

class McapParse {
 public:
  explicit McapParse(std::string path) { out_.path = std::move(path), out_.format = "mcap"; }
  Expected<void> records(const char* p, std::size_t n, bool in_chunk) {
    Cursor c(p, n);
    while (c.left() > 0) {
      const std::size_t at = c.at();
      const auto op = c.get<std::uint8_t>();
      const auto length = c.get<std::uint64_t>();
      const std::string body = c.bytes(length);
      if (!c.ok()) {
        // A file cut short (a killed writer): what came before stands.
        if (!in_chunk) return {};
        return fail(out_.path + ": a chunk's record at " + std::to_string(at) + " runs past it");
      }
      if (auto ok = record(op, body); !ok) return ok;
      if (op == mcap::kFooter) return {};
    }
    return {};
  }
  RecordedColumns& result() { return out_; }

 private:
  Expected<void> record(std::uint8_t op, const std::string& body) {
    Cursor c(body.data(), body.size());
    switch (op) {
      case mcap::kSchema: {
        const auto id = c.get<std::uint16_t>();
        c.string();  // name
        const std::string encoding = c.string();
        const std::string data = c.string();
        if (c.ok() && encoding == "ros2msg") schemas_[id] = ros2_fields(data);
        break;
      }
      case mcap::kChannel: {
        const auto id = c.get<std::uint16_t>();
        const auto schema = c.get<std::uint16_t>();
        c.string();  // topic
        const std::string encoding = c.string();
        if (!c.ok() || channels_.count(id) > 0) break;
        McapChannel ch;
        if (encoding == "cdr" && schemas_.count(schema) > 0) ch.fields = schemas_[schema];
        for (const auto& f : ch.fields) {
          ch.column.push_back(static_cast<int>(out_.names.size()));
          out_.names.push_back(f.name);
          out_.values.emplace_back();
        }
        channels_[id] = std::move(ch);
        break;
      }
      case mcap::kMessage: {
        const auto id = c.get<std::uint16_t>();
        c.get<std::uint32_t>();
        c.get<std::uint64_t>();
        c.get<std::uint64_t>();
        const auto it = channels_.find(id);
        if (!c.ok() || it == channels_.end()) {
          return fail(out_.path + ": a message on channel " + std::to_string(id) +
                      ", which has no channel record before it");
        }
        const McapChannel& ch = it->second;
        if (ch.fields.empty()) break;
        if (c.left() != 4 + 8 * ch.fields.size()) {
          return fail(out_.path + ": a message of " + std::to_string(c.left()) +
                      " bytes on channel " + std::to_string(id) + ", its schema has " +
                      std::to_string(ch.fields.size()) + " fields");
        }
        c.bytes(4);  // the CDR header
        for (std::size_t i = 0; i < ch.fields.size(); ++i) {
          const auto w = c.get<std::uint64_t>();
          const std::string& t = ch.fields[i].type;
          const double v = t == "float64" ? std::bit_cast<double>(w)
                           : t == "int64" ? static_cast<double>(static_cast<std::int64_t>(w))
                                          : static_cast<double>(w);
          out_.values[static_cast<std::size_t>(ch.column[i])].push_back(v);
        }
        break;
      }
      case mcap::kChunk: {
        c.get<std::uint64_t>();
        c.get<std::uint64_t>();
        const auto size = c.get<std::uint64_t>();
        c.get<std::uint32_t>();
        const std::string compression = c.string();
        const auto length = c.get<std::uint64_t>();
        const std::string data = c.bytes(length);
        if (!c.ok()) return fail(out_.path + ": a chunk that runs past its record");
        if (compression.empty()) return records(data.data(), data.size(), true);
        if (compression != "zstd") {
          return fail(out_.path + ": a chunk compressed with '" + compression +
                      "' (this reader: zstd or none)");
        }
        // The rig's chunks are 1 MiB; a stated size beyond this is damage, not a reason to
        // allocate it.
        if (size > (std::uint64_t{256} << 20)) {
          return fail(out_.path + ": a chunk of " + std::to_string(size) +
                      " bytes uncompressed (over 256 MiB)");
        }
        std::string plain(size, '\0');
        const std::size_t n = ZSTD_decompress(plain.data(), plain.size(), data.data(), data.size());
        if (ZSTD_isError(n) != 0 || n != size) {
          return fail(out_.path + ": a chunk that does not decompress to its stated size");
        }
        return records(plain.data(), plain.size(), true);
      }
      case mcap::kAttachment: {
        c.get<std::uint64_t>();
        c.get<std::uint64_t>();
        const std::string name = c.string();
        c.string();
        const auto length = c.get<std::uint64_t>();
        const std::string data = c.bytes(length);
        if (c.ok() && name.rfind("config", 0) == 0 && name.find(".toml") != std::string::npos) {
          out_.config_toml = data;
        }
        break;
      }
      default:
        break;
    }
    return {};
  }
  RecordedColumns out_;
  std::map<std::uint16_t, std::vector<McapField>> schemas_;
  std::map<std::uint16_t, McapChannel> channels_;
};

}  // namespace

// Columns of unequal length (a killed file's last record, cut between its groups): the rows
// that every column has.
Expected<RecordedColumns> even_columns(RecordedColumns r) {
  if (r.names.empty()) return fail(r.path + ": no columns the rig wrote");
  std::size_t rows = r.values[0].size();
  for (const auto& v : r.values) rows = std::min(rows, v.size());
  for (auto& v : r.values) v.resize(rows);
  r.rows = rows;
  return r;
}

int RecordedColumns::column(const std::string& name) const {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

Expected<RecordedColumns> read_mcap(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path + ": cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_mcap(ss.str(), path);
}

Expected<RecordedColumns> parse_mcap(const std::string& file, const std::string& path) {
  if (file.size() < mcap::kMagicSize ||
      file.compare(0, mcap::kMagicSize, mcap::kMagic, mcap::kMagicSize) != 0) {
    return fail(path + ": not an MCAP file (no magic)");
  }
  McapParse parse(path);
  if (auto ok = parse.records(file.data() + 8, file.size() - 8, false); !ok) return ok.error();
  return even_columns(std::move(parse.result()));
}

Expected<RecordedColumns> read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) return fail(path + ": cannot be read");
  RecordedColumns r;
  r.path = path;
  r.format = "csv";
  // A log from another machine may end its lines with CR LF.
  const auto chomp = [](std::string& l) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
  };
  std::string line;
  if (!std::getline(in, line)) return fail(path + ": empty");
  chomp(line);
  for (std::stringstream ss(line); std::getline(ss, line, ',');) {
    r.names.push_back(line);
    r.values.emplace_back();
  }
  std::size_t n = 1;
  for (std::string row; std::getline(in, row);) {
    ++n;
    chomp(row);
    if (row.empty()) continue;
    std::size_t c = 0;
    for (std::stringstream ss(row); std::getline(ss, line, ',');) {
      if (c < r.values.size()) {
        // A field that is not a number (nan, inf) stays as strtod reads it.
        r.values[c].push_back(std::strtod(line.c_str(), nullptr));
      }
      ++c;
    }
    if (c != r.names.size()) {
      return fail(path + ":" + std::to_string(n) + ": " + std::to_string(c) +
                  " fields, the header has " + std::to_string(r.names.size()));
    }
  }
  auto e = even_columns(std::move(r));
  if (e && e->rows == 0) return fail(path + ": no rows");
  return e;
}

Expected<RecordedColumns> read_recording(const std::string& path) {
  const std::string ext = extension(path);
  if (ext == "mcap") return read_mcap(path);
  if (ext == "h5" || ext == "hdf5") return read_hdf5(path);
  if (ext == "csv") return read_csv(path);
  return fail(path + ": not a recording by its name (.mcap, .h5, .hdf5 or .csv)");
}

}  // namespace hil::recording
