#pragma once
// The calling thread's SCHED_FIFO priority: asked for, or tried and undone (a set-up helper of
// threads that run beside the loops, such as the DDS bridge's). @nonrt
#include <sched.h>

#include <pthread.h>

namespace hil {

/// The calling thread onto its priority (0: left as it is); refused, it stays as it was.
inline void set_fifo_priority(int priority) noexcept {
  if (priority <= 0) return;
  sched_param sp{};
  sp.sched_priority = priority;
  (void)pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
}

/// Whether this process may run threads SCHED_FIFO at that priority: tried on the calling
/// thread and undone.
inline bool fifo_priority_allowed(int priority) noexcept {
  int policy = 0;
  sched_param was{};
  if (pthread_getschedparam(pthread_self(), &policy, &was) != 0) return false;
  sched_param sp{};
  sp.sched_priority = priority;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0) return false;
  (void)pthread_setschedparam(pthread_self(), policy, &was);
  return true;
}

}  // namespace hil
