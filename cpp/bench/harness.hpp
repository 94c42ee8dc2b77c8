// Timing harness of the C++ benchmark: per-call wall time with the clock's own
// cost subtracted, medians and tail percentiles, and heap allocations counted.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "count_allocations.hpp"

#ifdef __linux__
#include <sched.h>
#endif

namespace telesar_bench {

using Clock = std::chrono::steady_clock;

// What one case measured [ns per call]: the statistics of the round with the
// lowest 99.9th percentile (the rounds differ by what else the machine did),
// and that percentile in the worst round.
struct Stats {
  std::string name;
  double median_ns = 0, p999_ns = 0, mean_ns = 0, min_ns = 0, p999_worst_round_ns = 0;
  long calls = 0;
  double allocations_per_call = 0;
};

inline constexpr int kRounds = 10;

// Deterministic uniform numbers (splitmix64), the same on every platform.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  double uniform(double lo, double hi) {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return lo + (hi - lo) * static_cast<double>(z >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t state_;
};

inline double percentile(std::vector<double>& sorted, double p) {
  const size_t i = static_cast<size_t>(p * static_cast<double>(sorted.size() - 1) + 0.5);
  return sorted[std::min(i, sorted.size() - 1)];
}

// Keeps the process on the CPU it runs on (no migrations mid-measurement; Linux only).
inline void pin_to_current_cpu() {
#ifdef __linux__
  const int cpu = sched_getcpu();
  if (cpu < 0) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  sched_setaffinity(0, sizeof set, &set);
#endif
}

// Median cost of reading the clock twice [ns]: subtracted from every sample.
inline double clock_overhead_ns() {
  std::vector<double> s(20000);
  for (double& v : s) {
    const Clock::time_point a = Clock::now();
    const Clock::time_point b = Clock::now();
    v = std::chrono::duration<double, std::nano>(b - a).count();
  }
  std::sort(s.begin(), s.end());
  return percentile(s, 0.5);
}

// Calls f(k) warmup times, then times `repeat` calls one by one in kRounds rounds.
template <typename F>
Stats measure(const std::string& name, F&& f, long warmup, long repeat, double overhead_ns) {
  const long per_round = repeat / kRounds;
  std::vector<double> samples(static_cast<size_t>(per_round));
  for (long k = 0; k < warmup; ++k) f(k);
  Stats best;
  best.name = name;
  best.p999_ns = 1e300;
  long allocated = 0, k = warmup;
  for (int round = 0; round < kRounds; ++round) {
    const long before = allocations();
    for (double& sample : samples) {
      const Clock::time_point a = Clock::now();
      f(k++);
      const Clock::time_point b = Clock::now();
      sample = std::max(0.0, std::chrono::duration<double, std::nano>(b - a).count() - overhead_ns);
    }
    allocated += allocations() - before;
    double sum = 0;
    for (double v : samples) sum += v;
    std::sort(samples.begin(), samples.end());
    const double p999 = percentile(samples, 0.999);
    best.p999_worst_round_ns = std::max(best.p999_worst_round_ns, p999);
    if (p999 < best.p999_ns) {
      best.p999_ns = p999;
      best.median_ns = percentile(samples, 0.5);
      best.mean_ns = sum / static_cast<double>(per_round);
      best.min_ns = samples.front();
    }
  }
  best.calls = per_round * kRounds;
  best.allocations_per_call = static_cast<double>(allocated) / static_cast<double>(best.calls);
  return best;
}

}  // namespace telesar_bench
