#pragma once
// A spin-wait hint: tells the core this is a busy-wait loop (x86 PAUSE, ARM YIELD), which saves
// power and lets a sibling hyper-thread run. The one place with a CPU's own instruction.
namespace hil {

inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__) || defined(__arm__)
  asm volatile("yield" ::: "memory");
#else
  asm volatile("" ::: "memory");  // at least not optimised into an empty loop
#endif
}

}  // namespace hil
