// The recordings' cost per record on the writer thread (the drain), for each format: the CSV
// row (to_chars, one fwrite), the MCAP writer (a CDR message per signal group, zstd chunks,
// message indexes) and the HDF5 writer (chunked, deflate), into real files. Two records: the
// controller's of the paper's table (38 columns: 5 sensors, theta, timing), and a synthetic one
// of 32 sensor signals and 8 commands (t_s, k and 40 noisy values, 4 groups). At 4 kHz a
// format keeps up when 4000 records take well under a second of the writer thread.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include "recording/hdf5_writer.hpp"
#include "recording/mcap_writer.hpp"
#include "rig/csv_row.hpp"

namespace fs = std::filesystem;
using namespace hil::recording;

namespace {

struct Synthetic {
  std::string header;
  RecordLayout layout;
  std::vector<ColumnType> types;
};

// columns: k, t_s, then `signals` values (the first 5 named as the paper's sensors' columns).
Synthetic synthetic(int signals, int commands) {
  Synthetic s;
  s.header = "k,t_s";
  s.types = {ColumnType::kUint64, ColumnType::kFloat64};
  for (int i = 0; i < signals; ++i) s.header += ",sensor_s" + std::to_string(i);
  for (int i = 0; i < commands; ++i) s.header += ",command_c" + std::to_string(i);
  s.header += ",latency_us,exec_us";
  auto l = make_layout("controller", s.header, s.types, nullptr, [](const std::string& c) {
    return c.rfind("sensor_", 0) == 0    ? std::string("sensors")
           : c.rfind("command_", 0) == 0 ? std::string("commands")
                                         : std::string("timing");
  });
  s.layout = *l;
  return s;
}

// Record n: a sine per signal plus ADC-like noise of 16 bits (what compresses as real data).
void fill(RecordWords& w, std::size_t columns, std::uint64_t n, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, 1.0 / 32768.0);
  w.count = static_cast<std::uint32_t>(columns);
  w.word[0] = n;
  const double t = static_cast<double>(n) * 2.5e-4;
  w.word[1] = std::bit_cast<std::uint64_t>(t);
  for (std::size_t c = 2; c < columns; ++c) {
    const double v = std::sin(6.283 * t * (1.0 + 0.1 * static_cast<double>(c))) + noise(rng);
    w.word[c] = std::bit_cast<std::uint64_t>(std::round(v * 32768.0) / 32768.0);
  }
}

fs::path scratch(const char* name) {
  return fs::temp_directory_path() / ("hil_bench_" + std::to_string(::getpid()) + name);
}

// The records are made before the timed loop (a sine and noise per value cost more than
// writing them): 8192 of them, 2 s at 4 kHz, cycled.
template <typename Write>
void run(benchmark::State& state, const Synthetic& s, Write&& write) {
  std::mt19937_64 rng(42);  // seeded: the same records every run
  std::vector<RecordWords> records(8192);
  for (std::size_t i = 0; i < records.size(); ++i)
    fill(records[i], s.layout.columns.size(), i, rng);
  std::uint64_t n = 0;
  for (auto _ : state) {
    RecordWords& w = records[n % records.size()];
    w.word[0] = n++;
    write(w);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(n));
  state.counters["columns"] = static_cast<double>(s.layout.columns.size());
}

void BM_Csv(benchmark::State& state) {
  const Synthetic s = synthetic(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const fs::path p = scratch("a.csv");
  std::FILE* f = std::fopen(p.c_str(), "w");
  std::setvbuf(f, nullptr, _IOFBF, 1 << 20);
  run(state, s, [&](const RecordWords& w) {
    hil::rig::CsvRow row;
    row.integer("k", w.word[0]).fixed("t_s", std::bit_cast<double>(w.word[1]), 6);
    for (std::size_t c = 2; c < w.count; ++c) row.sci("v", std::bit_cast<double>(w.word[c]), 9);
    row.write(f);
  });
  std::fclose(f);
  state.counters["bytes_per_record"] =
      static_cast<double>(fs::file_size(p)) / static_cast<double>(state.iterations());
  fs::remove(p);
}

// A recording writer (RecordSink) over the records, into a real file.
template <typename Open>
void sink(benchmark::State& state, const char* name, Open&& open) {
  const Synthetic s = synthetic(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const fs::path p = scratch(name);
  std::unique_ptr<RecordSink> w = open(p, s.layout);
  run(state, s, [&](const RecordWords& r) { w->record(r.word.data()); });
  (void)w->close({});
  state.counters["bytes_per_record"] =
      static_cast<double>(fs::file_size(p)) / static_cast<double>(state.iterations());
  fs::remove(p);
}

void BM_Mcap(benchmark::State& state) {
  sink(state, "a.mcap", [](const fs::path& p, const RecordLayout& l) {
    return std::unique_ptr<RecordSink>(std::move(*McapWriter::open(p, l, {}, {})));
  });
}

void BM_Hdf5(benchmark::State& state) {
  sink(state, "a.h5", [](const fs::path& p, const RecordLayout& l) {
    return std::unique_ptr<RecordSink>(std::move(*Hdf5Writer::open(p, l, {})));
  });
}

}  // namespace

// {signals, commands}: the paper's table's size (5 + 31 other columns, as 36 values), and the
// synthetic 32 sensors and 8 commands.
BENCHMARK(BM_Csv)->Args({36, 1})->Args({32, 8})->Iterations(80000);
BENCHMARK(BM_Mcap)->Args({36, 1})->Args({32, 8})->Iterations(80000);
BENCHMARK(BM_Hdf5)->Args({36, 1})->Args({32, 8})->Iterations(80000);
BENCHMARK_MAIN();
