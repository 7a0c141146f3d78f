// The waits of the threads of one process (the team's members, the ranks of a ThreadComm): a short busy spin, then
// a futex sleep.
#pragma once
#include <atomic>
#include <chrono>

namespace sedem::parallel {

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Waits until `done(value)` holds: spins with pauses for up to 50 us (the gap between two loops of a step is shorter),
// then sleeps on `value` (counted in `sleepers`, so that whoever changes it knows to notify). No yield: with other
// work on the machine, a yield hands the core to it for a whole time slice, while a sleeper is woken at once.
template <class T, class Done>
T wait_until(const std::atomic<T>& value, std::atomic<int>& sleepers, Done done) {
  T now = value.load(std::memory_order_acquire);
  if (done(now)) return now;
  const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(50);
  for (int i = 1;; ++i) {
    cpu_relax();
    now = value.load(std::memory_order_acquire);
    if (done(now)) return now;
    if (i % 64 == 0 && std::chrono::steady_clock::now() >= until) break;
  }
  sleepers.fetch_add(1, std::memory_order_seq_cst);
  while (!done(now = value.load(std::memory_order_seq_cst))) value.wait(now, std::memory_order_seq_cst);
  sleepers.fetch_sub(1, std::memory_order_relaxed);
  return now;
}

}  // namespace sedem::parallel
