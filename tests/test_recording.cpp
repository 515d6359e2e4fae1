// The recordings module: layouts (units, groups, types), the MCAP and HDF5 writers read back
// by the rig's own reader value for value (the readers no one here wrote are the integration
// tests'), a cut MCAP file read to its last chunk, and a damaged one refused by name.
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "recording/hdf5_writer.hpp"
#include "recording/mcap_writer.hpp"
#include "recording/memory_record.hpp"
#include "recording/recording_reader.hpp"

namespace fs = std::filesystem;
using namespace hil::recording;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("hil_recording_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

RecordLayout layout() {
  auto l = make_layout(
      "controller", "k,t_s,stamp_ns,x1_m,x2_m_s,x3_pa,u_ma,sensor_p_a",
      {ColumnType::kUint64, ColumnType::kFloat64, ColumnType::kInt64},
      [](const std::string& c) { return c == "sensor_p_a" ? std::string("bar") : std::string(); },
      [](const std::string& c) {
        return c == "u_ma"                                          ? std::string("commands")
               : c.rfind("x", 0) == 0 || c.rfind("sensor_", 0) == 0 ? std::string("sensors")
                                                                    : std::string("timing");
      });
  EXPECT_TRUE(l.has_value());
  return *l;
}

// Row n of the test: integers, a NaN, a negative stamp, values no print keeps exactly.
std::array<std::uint64_t, 8> row(std::uint64_t n) {
  const double t = static_cast<double>(n) * 1e-3;
  return {n,
          std::bit_cast<std::uint64_t>(t),
          static_cast<std::uint64_t>(std::int64_t{-5} + static_cast<std::int64_t>(n)),
          std::bit_cast<std::uint64_t>(std::sin(t) / 3.0),
          std::bit_cast<std::uint64_t>(n == 7 ? NAN : std::cos(t) / 7.0),
          std::bit_cast<std::uint64_t>(2e6 + t / 9.0),
          std::bit_cast<std::uint64_t>(-10.0 + 1e-12 * static_cast<double>(n)),
          std::bit_cast<std::uint64_t>(1.0 / (1.0 + static_cast<double>(n)))};
}

void expect_rows(const RecordedColumns& r, std::size_t rows) {
  ASSERT_EQ(r.rows, rows);
  ASSERT_EQ(r.names.size(), 8u);
  const std::vector<std::string> order = {"k",      "t_s",   "stamp_ns", "x1_m",
                                          "x2_m_s", "x3_pa", "u_ma",     "sensor_p_a"};
  for (std::size_t n = 0; n < rows; ++n) {
    const auto w = row(n);
    EXPECT_EQ(r.values[static_cast<std::size_t>(r.column("k"))][n], static_cast<double>(n));
    EXPECT_EQ(r.values[static_cast<std::size_t>(r.column("stamp_ns"))][n],
              static_cast<double>(static_cast<std::int64_t>(w[2])));
    for (std::size_t c : {1u, 3u, 4u, 5u, 6u, 7u}) {
      const double got = r.values[static_cast<std::size_t>(r.column(order[c]))][n];
      EXPECT_EQ(std::bit_cast<std::uint64_t>(got), w[c]) << order[c] << " row " << n;
    }
  }
}

}  // namespace

TEST(RecordLayout, UnitsFromNamesAndTheTableGroupsAndTypes) {
  const RecordLayout l = layout();
  EXPECT_EQ(l.time_column, 1);
  EXPECT_EQ(l.columns[3].unit, "m");
  EXPECT_EQ(l.columns[4].unit, "m/s");
  EXPECT_EQ(l.columns[5].unit, "Pa");
  EXPECT_EQ(l.columns[6].unit, "mA");
  EXPECT_EQ(l.columns[7].unit, "bar");  // the table's, not the name's
  EXPECT_EQ(l.columns[0].type, ColumnType::kUint64);
  EXPECT_EQ(l.columns[2].type, ColumnType::kInt64);
  EXPECT_EQ(l.columns[7].type, ColumnType::kFloat64);
  EXPECT_EQ(l.groups(), (std::vector<std::string>{"timing", "sensors", "commands"}));
  EXPECT_EQ(unit_from_name("load_force_n"), "N");
  EXPECT_EQ(unit_from_name("phase"), "");
  EXPECT_FALSE(make_layout("plant", "k,x1_m", {}, nullptr, [](const std::string&) {
                 return std::string("g");
               }).has_value());  // no t_s
}

TEST(McapWriter, ARecordingReadsBackBitForBit) {
  const fs::path p = scratch("a.mcap");
  McapOptions o;
  o.chunk_bytes = 4096;  // several chunks
  auto w =
      McapWriter::open(p, layout(), o, {{"config", "config.controller.toml", "text/x", "a = 1\n"}});
  ASSERT_TRUE(w.has_value()) << w.error().message;
  for (std::uint64_t n = 0; n < 500; ++n) (*w)->record(row(n).data());
  (*w)->event(0.25, 1, 3.5, "a \"quoted\" event");
  ASSERT_TRUE((*w)->close({{"summary", "controller_summary.json", "application/json", "{}"}}));
  auto r = read_recording(p);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  expect_rows(*r, 500);
  EXPECT_EQ(r->config_toml, "a = 1\n");
  EXPECT_EQ(r->format, "mcap");
  EXPECT_NE(McapWriter::group_definition(layout(), "sensors").find("float64 sensor_p_a  # [bar]"),
            std::string::npos);
}

TEST(McapWriter, AFileCutShortReadsToItsLastChunkAndDamageIsNamed) {
  const fs::path p = scratch("cut.mcap");
  McapOptions o;
  o.chunk_bytes = 2048;
  o.compression = Compression::kNone;
  {
    auto w = McapWriter::open(p, layout(), o, {});
    ASSERT_TRUE(w.has_value());
    for (std::uint64_t n = 0; n < 300; ++n) (*w)->record(row(n).data());
    ASSERT_TRUE((*w)->close({}));
  }
  std::string bytes;
  {
    std::ifstream in(p, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // Cut at every 97th byte: never a crash; what reads is a prefix of the rows, whole rows.
  std::size_t last_rows = 0;
  for (std::size_t cut = 8; cut < bytes.size(); cut += 97) {
    const fs::path c = scratch("cut_part.mcap");
    std::ofstream(c, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(cut));
    auto r = read_mcap(c);
    if (!r) continue;  // too short to hold a column
    EXPECT_GE(r->rows, last_rows);
    last_rows = r->rows;
    if (r->rows > 0) expect_rows(*r, r->rows);
  }
  EXPECT_GT(last_rows, 200u);
  // Not a recording: refused by name, never a crash.
  const fs::path b = scratch("bad.mcap");
  std::ofstream(b, std::ios::binary) << bytes.substr(0, 8) << std::string("not mcap records");
  std::ofstream(scratch("nomagic.mcap"), std::ios::binary) << "garbage";
  auto nomagic = read_mcap(scratch("nomagic.mcap"));
  ASSERT_FALSE(nomagic.has_value());
  EXPECT_NE(nomagic.error().message.find("not an MCAP file"), std::string::npos);
  EXPECT_FALSE(read_mcap(b).has_value());
}

TEST(Hdf5Writer, ARecordingReadsBackBitForBit) {
  const fs::path p = scratch("a.h5");
  auto w =
      Hdf5Writer::open(p, layout(), {{"config", "config.controller.toml", "text/x", "b = 2\n"}});
  ASSERT_TRUE(w.has_value()) << w.error().message;
  // more than a chunk of rows, and a partial one
  for (std::uint64_t n = 0; n < Hdf5Writer::kChunkRows + 123; ++n) (*w)->record(row(n).data());
  (*w)->event(1.0, 2, 0.0, "an error");
  (*w)->flush();
  ASSERT_TRUE((*w)->close({{"summary", "s.json", "application/json", "{}"}}));
  auto r = read_recording(p);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  expect_rows(*r, Hdf5Writer::kChunkRows + 123);
  EXPECT_EQ(r->config_toml, "b = 2\n");
  std::ofstream(scratch("not.h5")) << "garbage";
  EXPECT_FALSE(read_hdf5(scratch("not.h5")).has_value());
}

TEST(MemoryRecord, ARecordInMemoryIsTheWordsAsDoubles) {
  MemoryRecord m(layout());
  m.reserve(20);
  for (std::uint64_t n = 0; n < 20; ++n) m.record(row(n).data());
  ASSERT_EQ(m.rows(), 20u);
  ASSERT_EQ(m.values().size(), 20u * 8u);
  for (std::uint64_t n = 0; n < 20; ++n) {
    const auto w = row(n);
    const double* v = m.values().data() + n * 8;
    EXPECT_EQ(v[0], static_cast<double>(n));                                     // uint64
    EXPECT_EQ(v[2], static_cast<double>(static_cast<std::int64_t>(w[2])));       // int64 < 0
    for (std::size_t c : {1u, 3u, 4u, 5u, 6u, 7u}) {                             // doubles
      EXPECT_EQ(std::bit_cast<std::uint64_t>(v[c]), w[c]) << c << " row " << n;  // NaN too
    }
  }
}

TEST(CsvReader, TheDocumentedLayoutWithCrLfAndItsErrors) {
  const fs::path p = scratch("log.csv");
  std::ofstream(p) << "t_s,x1_m,u_ma\r\n0.0,1e-3,2.5\r\n0.001,nan,3\r\n";
  auto r = read_recording(p);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->rows, 2u);
  EXPECT_EQ(r->column("u_ma"), 2);
  EXPECT_TRUE(std::isnan(r->values[1][1]));
  std::ofstream(p) << "t_s,x1_m\n0.0\n";
  auto bad = read_recording(p);
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("log.csv:2: 1 fields, the header has 2"), std::string::npos);
  EXPECT_FALSE(read_recording(scratch("x.txt")).has_value());
}
