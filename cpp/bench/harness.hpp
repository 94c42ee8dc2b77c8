// Timing harness of the C++ benchmark: per-call wall time with the clock's own
// cost subtracted, medians and tail percentiles, and heap allocations counted.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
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

// The cases of a benchmark, timed call by call in kRounds rounds each. The cases take
// turns round by round, so that each case's rounds spread over the whole run and a burst
// of activity elsewhere on the machine spoils rounds of several cases, not all of one.
class Suite {
 public:
  Suite(long warmup, long repeat, double overhead_ns)
      : warmup_(warmup),
        per_round_(repeat / kRounds),
        overhead_ns_(overhead_ns),
        samples_(static_cast<size_t>(per_round_)) {}

  // f(k) is one call; k counts the calls of this case.
  template <typename F>
  void add(const std::string& name, F f) {
    Case c;
    c.best.name = name;
    c.best.p999_ns = 1e300;
    c.round = [this, f](Case& self) mutable { time_round(f, self); };
    c.warm = [f](long k) mutable { f(k); };
    cases_.push_back(std::move(c));
  }

  // Warms every case up, runs the rounds; the statistics of every case, in order.
  std::vector<Stats> run() {
    for (Case& c : cases_)
      for (long k = 0; k < warmup_; ++k) c.warm(k);
    for (Case& c : cases_) c.k = warmup_;
    for (int round = 0; round < kRounds; ++round)
      for (Case& c : cases_) c.round(c);
    std::vector<Stats> out;
    for (Case& c : cases_) {
      c.best.calls = per_round_ * kRounds;
      c.best.allocations_per_call = static_cast<double>(c.allocated) / static_cast<double>(c.best.calls);
      out.push_back(c.best);
    }
    return out;
  }

 private:
  struct Case {
    Stats best;
    long k = 0, allocated = 0;
    std::function<void(Case&)> round;
    std::function<void(long)> warm;
  };

  template <typename F>
  void time_round(F& f, Case& c) {
    const long before = allocations();
    for (double& sample : samples_) {
      const Clock::time_point a = Clock::now();
      f(c.k++);
      const Clock::time_point b = Clock::now();
      sample = std::max(0.0, std::chrono::duration<double, std::nano>(b - a).count() - overhead_ns_);
    }
    c.allocated += allocations() - before;
    double sum = 0;
    for (double v : samples_) sum += v;
    std::sort(samples_.begin(), samples_.end());
    const double p999 = percentile(samples_, 0.999);
    c.best.p999_worst_round_ns = std::max(c.best.p999_worst_round_ns, p999);
    if (p999 < c.best.p999_ns) {
      c.best.p999_ns = p999;
      c.best.median_ns = percentile(samples_, 0.5);
      c.best.mean_ns = sum / static_cast<double>(per_round_);
      c.best.min_ns = samples_.front();
    }
  }

  long warmup_, per_round_;
  double overhead_ns_;
  std::vector<double> samples_;
  std::vector<Case> cases_;
};

}  // namespace telesar_bench
