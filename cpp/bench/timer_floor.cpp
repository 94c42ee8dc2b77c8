// telesar_timer_floor RATE_HZ SECONDS [PRIORITY] [CPU]: the floor of a periodic loop here.
//
// A bare loop that sleeps to absolute deadlines on CLOCK_MONOTONIC (clock_nanosleep,
// TIMER_ABSTIME) and does nothing else: the wake-up latencies any loop on this machine
// gets, which the C++ host's are compared with in the same run (`telesar hw bench`).
// PRIORITY > 0 asks for SCHED_FIFO, CPU >= 0 pins the thread; each is reported granted
// or refused. Prints one JSON object: wakeup_us_{p50,p99,p999,max}, late_ticks (woken
// more than one period late), ticks, and what was granted.
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

long long now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<long long>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())));
  return v[k];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: telesar_timer_floor RATE_HZ SECONDS [PRIORITY] [CPU]\n");
    return 2;
  }
  const double rate = std::atof(argv[1]), seconds = std::atof(argv[2]);
  const int priority = argc > 3 ? std::atoi(argv[3]) : 0, cpu = argc > 4 ? std::atoi(argv[4]) : -1;
  if (!(rate > 0.0 && rate <= 100000.0) || !(seconds > 0.0 && seconds <= 3600.0)) {
    std::fprintf(stderr, "RATE_HZ must be in (0, 100000] and SECONDS in (0, 3600]\n");
    return 2;
  }

  // Real-time settings, each reported.
  const char* fifo = "not asked";
  if (priority > 0) {
    sched_param sp{};
    sp.sched_priority = priority;
    fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0 ? "granted" : "refused";
  }
  const char* pinned = "not asked";
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    pinned = pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0 ? "granted" : "refused";
  }
  const char* locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? "granted" : "refused";

  // The loop: sleep to each absolute deadline, record how late the wake-up was.
  const long long period = static_cast<long long>(1e9 / rate);
  const long ticks = static_cast<long>(seconds * rate);
  std::vector<double> wakeup_us(static_cast<std::size_t>(ticks));
  long late = 0;
  long long deadline = now_ns() + period;
  for (long k = 0; k < ticks; ++k) {
    timespec ts{static_cast<time_t>(deadline / 1000000000LL), static_cast<long>(deadline % 1000000000LL)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    const long long lateness = now_ns() - deadline;
    wakeup_us[static_cast<std::size_t>(k)] = static_cast<double>(lateness) * 1e-3;
    if (lateness > period) ++late;
    deadline += period;
  }
  const double max_us = *std::max_element(wakeup_us.begin(), wakeup_us.end());
  std::printf(
      "{\"wakeup_us_p50\": %.3f, \"wakeup_us_p99\": %.3f, \"wakeup_us_p999\": %.3f, \"wakeup_us_max\": %.3f, "
      "\"late_ticks\": %ld, \"ticks\": %ld, \"sched_fifo\": \"%s\", \"affinity\": \"%s\", \"mlockall\": \"%s\"}\n",
      percentile(wakeup_us, 0.5), percentile(wakeup_us, 0.99), percentile(wakeup_us, 0.999), max_us, late, ticks, fifo,
      pinned, locked);
  return 0;
}
