// What this machine does to the threads of one process, measured beside the bench (run_bench.py prints it with its
// results): the same memory-bound loop (a random read and a dependent store per element, 1.5 MB per worker) run by
//   - one thread;
//   - two threads, each on its own pages, all of them inside one 2 MB-aligned region of the address space;
//   - two threads, each in its own 2 MB-aligned region;
//   - two processes (fork), each on its own pages of one shared 2 MB-aligned region (the layout of the second case);
// and the round trip of one cache line between two threads pinned to CPUs 0 and 1. On a machine that treats an
// address space evenly, the three two-worker cases take the time of one worker. On this project's VM the second
// took 2.1-3x that time while the fourth, the same pages in two address spaces, did not: the threads of one
// process pay where they write near each other, processes (MPI ranks, LIGGGHTS) do not. README, Performance.
//
// Usage: sedem_address_space_probe [--passes N]; prints one JSON object on stdout (medians of 3, interleaved).
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

namespace {

constexpr std::size_t kRegion = std::size_t{2} << 20;  // 2 MB
constexpr std::size_t kValues = std::size_t{1} << 17;  // 1 MB of doubles per worker, 0.5 MB of indices

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The loop of one worker on its own values and indices; returns a checksum so that it is not optimized away.
double loop(double* values, std::uint32_t* index, int worker, int passes) {
  for (std::size_t i = 0; i < kValues; ++i) {
    values[i] = 0.5 * static_cast<double>(i);
    index[i] = static_cast<std::uint32_t>((i * 2654435761u + static_cast<std::size_t>(worker)) % kValues);
  }
  double sum = 0;
  for (int pass = 0; pass < passes; ++pass)
    for (std::size_t i = 0; i < kValues; ++i) {
      sum += values[index[i]];
      values[i] = sum * 1e-9;
    }
  return sum;
}

// Anonymous memory of `bytes`, 2 MB-aligned (shared across fork when `shared`).
char* map_aligned(std::size_t bytes, bool shared) {
  const std::size_t len = bytes + kRegion;
  void* p = mmap(nullptr, len, PROT_READ | PROT_WRITE, (shared ? MAP_SHARED : MAP_PRIVATE) | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) {
    std::perror("sedem_address_space_probe: mmap");
    std::exit(1);
  }
  const auto at = (reinterpret_cast<std::uintptr_t>(p) + kRegion - 1) / kRegion * kRegion;
  return reinterpret_cast<char*>(at);
}

// Worker w's values and indices inside one region of 4 MB (disjoint pages) or in a region of its own.
double* values_of(char* base, int w, bool own) {
  return reinterpret_cast<double*>(base + (own ? 0 : w * (kRegion / 2)));
}
std::uint32_t* index_of(char* base, int w, bool own) {
  return reinterpret_cast<std::uint32_t*>(base + (own ? kRegion : kRegion + w * (kRegion / 4)));
}

double threads(int count, bool own_regions, int passes, double& checksum) {
  std::vector<char*> base(count);
  char* shared = map_aligned(2 * kRegion, false);
  for (int w = 0; w < count; ++w) base[w] = own_regions ? map_aligned(2 * kRegion, false) : shared;
  std::vector<double> sums(static_cast<std::size_t>(count) * 8);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> team;
  for (int w = 0; w < count; ++w)
    team.emplace_back([&, w] {
      sums[static_cast<std::size_t>(w) * 8] =
          loop(values_of(base[w], w, own_regions), index_of(base[w], w, own_regions), w, passes);
    });
  for (auto& t : team) t.join();
  const double wall = seconds_since(t0);
  for (int w = 0; w < count; ++w) checksum += sums[static_cast<std::size_t>(w) * 8];
  return wall;
}

double processes(int count, int passes) {
  char* base = map_aligned(2 * kRegion, true);
  const auto t0 = std::chrono::steady_clock::now();
  for (int w = 0; w < count; ++w) {
    const pid_t pid = fork();
    if (pid < 0) {
      std::perror("sedem_address_space_probe: fork");
      std::exit(1);
    }
    if (pid == 0) _exit(loop(values_of(base, w, false), index_of(base, w, false), w, passes) > 0 ? 0 : 1);
  }
  for (int w = 0; w < count; ++w) wait(nullptr);
  return seconds_since(t0);
}

void pin(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

// The round trip of one cache line between two threads on CPUs 0 and 1 [ns]; 0 with fewer than two CPUs.
double round_trip_ns() {
  if (std::thread::hardware_concurrency() < 2) return 0;
  constexpr int kTrips = 100000;
  alignas(64) static std::atomic<int> flag{0};
  flag.store(0);
  std::thread other([] {
    pin(1);
    for (int i = 0; i < kTrips; ++i) {
      while (flag.load(std::memory_order_acquire) != 2 * i + 1) {
      }
      flag.store(2 * i + 2, std::memory_order_release);
    }
  });
  pin(0);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kTrips; ++i) {
    flag.store(2 * i + 1, std::memory_order_release);
    while (flag.load(std::memory_order_acquire) != 2 * i + 2) {
    }
  }
  const double wall = seconds_since(t0);
  other.join();
  return wall / kTrips * 1e9;
}

}  // namespace

int main(int argc, char** argv) {
  int passes = 1500;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--passes" && a + 1 < argc) {
      passes = std::atoi(argv[++a]);
    } else {
      std::fprintf(stderr, "usage: sedem_address_space_probe [--passes N]  (N >= 1, default 1500)\n");
      return 2;
    }
  }
  if (passes < 1) {
    std::fprintf(stderr, "sedem_address_space_probe: --passes %d: expected an integer >= 1\n", passes);
    return 2;
  }
  // Each case three times, interleaved, and its median: the machine's speed drifts from second to second.
  double checksum = 0;
  std::vector<double> one, two_one_region, two_own_regions, two_processes;
  for (int repeat = 0; repeat < 3; ++repeat) {
    one.push_back(threads(1, false, passes, checksum));
    two_one_region.push_back(threads(2, false, passes, checksum));
    two_own_regions.push_back(threads(2, true, passes, checksum));
    two_processes.push_back(processes(2, passes));
  }
  const double trip = round_trip_ns();
  std::printf(
      "{\"one_thread_s\": %.4f, \"two_threads_one_region_s\": %.4f, \"two_threads_own_regions_s\": %.4f, "
      "\"two_processes_one_region_s\": %.4f, \"core_round_trip_ns\": %.1f, \"checksum\": %.6g}\n",
      median(one), median(two_one_region), median(two_own_regions), median(two_processes), trip, checksum);
  return 0;
}
