// The telemetry recorder as a killed process leaves it: a real child process records through
// the real rings and files and is killed by SIGKILL (no exit handlers, its stdio buffers lost);
// what it recorded up to a drain before the kill is in its files.
#include <gtest/gtest.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "rig/recorder.hpp"

namespace fs = std::filesystem;

namespace {

struct Row {
  int k = 0;
};

int count_lines(const fs::path& p, const std::string& containing = "") {
  std::ifstream in(p);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line.find(containing) != std::string::npos;
  return n;
}

TEST(Recorder, AKilledProcessKeepsWhatWasDrainedBeforeTheKill) {
  const fs::path dir = fs::temp_directory_path() / ("hil_recorder_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto log = std::make_shared<spdlog::logger>(
        "rec",
        std::make_shared<spdlog::sinks::basic_file_sink_mt>((dir / "events.log").string(), true));
    auto rec = hil::rig::Recorder<Row>::open(
        (dir / "rows.csv").string(), "k",
        [](std::FILE* f, const Row& r) { std::fprintf(f, "%d\n", r.k); }, log);
    if (!rec) ::_exit(2);
    for (int k = 0; k < 100; ++k) (*rec)->try_push(Row{k});
    (*rec)->event(hil::rig::make_event(hil::rig::Event::kInfo, 0.1, "a hundred rows"));
    // Twenty drains' time, then killed with everything still open.
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::raise(SIGKILL);
    ::_exit(3);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << status;
  // Header and the hundred rows (with stdio's buffer only: nothing, not even the header).
  EXPECT_EQ(count_lines(dir / "rows.csv"), 101);
  EXPECT_EQ(count_lines(dir / "events.log", "a hundred rows"), 1);
  fs::remove_all(dir);
}

}  // namespace
