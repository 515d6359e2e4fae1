#include "rig/worker.hpp"

#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <malloc.h>

namespace hil::rig {

Expected<WorkerLink> WorkerLink::open() {
  const int fd = ::dup(STDOUT_FILENO);
  if (fd < 0) return fail(std::string("worker: cannot keep stdout: ") + std::strerror(errno));
  std::fflush(stdout);
  if (::dup2(STDERR_FILENO, STDOUT_FILENO) < 0) {
    ::close(fd);
    return fail(std::string("worker: cannot move stdout to stderr: ") + std::strerror(errno));
  }
  return WorkerLink(fd);
}

Expected<bool> WorkerLink::next(const ProcessOptions& base, ProcessOptions& opts) {
  std::string line;
  if (!std::getline(std::cin, line)) return false;
  std::vector<std::string> fields;
  std::size_t from = 0;
  for (;;) {
    const std::size_t tab = line.find('\t', from);
    fields.push_back(line.substr(from, tab == std::string::npos ? std::string::npos : tab - from));
    if (tab == std::string::npos) break;
    from = tab + 1;
  }
  if (fields.size() < 3 || fields[0] != "case" || fields[1].empty() || fields[2].empty()) {
    return fail("worker: a case line is 'case<TAB>CONFIG<TAB>OUT[<TAB>SET...]', not '" +
                line.substr(0, 200) + "'");
  }
  opts = base;
  opts.config = fields[1];
  opts.out = fields[2];
  opts.sets.assign(fields.begin() + 3, fields.end());
  return true;
}

bool WorkerLink::write_all(const void* data, std::size_t n) {
  const auto* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

void WorkerLink::send_records(const std::string& stream, const recording::MemoryRecord& rec) {
  std::string head = "records " + stream + " " + std::to_string(rec.rows()) + " " +
                     std::to_string(rec.layout().columns.size()) + "\n";
  for (std::size_t i = 0; i < rec.layout().columns.size(); ++i) {
    head += (i ? "," : "") + rec.layout().columns[i].name;
  }
  head += "\n";
  static_assert(sizeof(double) == 8);
  if (write_all(head.data(), head.size())) {
    write_all(rec.values().data(), rec.values().size() * sizeof(double));
  }
}

void WorkerLink::started() { write_all("started\n", 8); }

void WorkerLink::done(int exit_code) {
  const std::string line = "done " + std::to_string(exit_code) + "\n";
  write_all(line.data(), line.size());
}

int run_worker(const ProcessOptions& base, const char* exe, const std::string& role,
               Resolve resolve, int (*run)(ProcessContext&)) {
  auto link = WorkerLink::open();
  if (!link) {
    std::fprintf(stderr, "%s: %s\n", exe, link.error().message.c_str());
    return 2;
  }
  install_stop_handlers();
  // A case's large buffers (its record's batch, the record in memory) stay in the heap when
  // freed, for the next case to take without faulting its pages in again.
  ::mallopt(M_MMAP_THRESHOLD, 1 << 30);
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
  // Each case pins the process to its core; the next one starts from the cores it was given.
  cpu_set_t given;
  CPU_ZERO(&given);
  const bool have_given = ::sched_getaffinity(0, sizeof given, &given) == 0;
  for (;;) {
    if (have_given) ::sched_setaffinity(0, sizeof given, &given);
    ProcessOptions opts;
    auto more = link->next(base, opts);
    if (!more) {
      std::fprintf(stderr, "%s: %s\n", exe, more.error().message.c_str());
      link->done(2);
      continue;
    }
    if (!*more) return 0;
    int rc = 0;
    auto ctx = start_process(opts, role, resolve);
    if (!ctx) {
      std::fprintf(stderr, "%s: %s\n", exe, ctx.error().message.c_str());
      record_refusal(opts, role, ctx.error().message);
      rc = 2;
    } else {
      ctx->worker = &*link;
      try {
        rc = run(*ctx);
      } catch (const std::exception& e) {
        ctx->log->error("fatal: {}", e.what());
        std::fprintf(stderr, "%s: fatal: %s\n", exe, e.what());
        rc = 1;
      }
    }
    std::fflush(stderr);
    link->done(rc);
    if (stop_requested()) return 130;
  }
}

}  // namespace hil::rig
