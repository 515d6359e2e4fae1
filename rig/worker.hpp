#pragma once
// A process that runs case after case for a sweep (plant_sim --worker, controller --worker):
// its cases arrive on stdin, one line each, and it answers on the stdout it was started with.
// Each case is a whole run - configuration loaded and validated, wire, loop, summary - in a
// fresh rig state; only the process stays. The protocol (scripts/sweep_run.py speaks it):
//
//   in:  case <TAB> CONFIG <TAB> OUT <TAB> SET <TAB> SET ...      (a --set each, in order)
//   out: started <LF>                                            (the loop begins)
//        records <SP> STREAM <SP> ROWS <SP> COLUMNS <LF> HEADER <LF> ROWS*COLUMNS doubles
//        (little-endian, row after row; only when the run reached its loop)
//        done <SP> EXIT_CODE <LF>
//
// The process's own stdout goes to its stderr, so that nothing else can interleave the replies.
#include <string>

#include "core/expected.hpp"
#include "recording/memory_record.hpp"
#include "rig/process.hpp"

namespace hil::rig {

class WorkerLink {
 public:
  /// @nonrt Takes over stdout as the reply channel.
  static Expected<WorkerLink> open();
  /// @nonrt The next case into opts (the worker's own options with the case's config, run
  /// folder and sets); false at the end of the input. A malformed line is an error naming it.
  Expected<bool> next(const ProcessOptions& base, ProcessOptions& opts);
  /// @nonrt The run reached its loop (a failure after this is the case's own, not its node's).
  void started();
  /// @nonrt The run's record, before done().
  void send_records(const std::string& stream, const recording::MemoryRecord& rec);
  /// @nonrt The case's exit code: the case is over.
  void done(int exit_code);

 private:
  explicit WorkerLink(int fd) : fd_(fd) {}
  bool write_all(const void* data, std::size_t n);
  int fd_ = -1;
};

/// @nonrt The worker's loop: cases until the input ends or a stop is requested; returns the
/// process's exit code (0, or 2 if the link could not be opened).
int run_worker(const ProcessOptions& base, const char* exe, const std::string& role,
               Resolve resolve, int (*run)(ProcessContext&));

}  // namespace hil::rig
