// The C++ CAN host's thread mode: ticks on absolute CLOCK_MONOTONIC deadlines, scheduling asked.
#include "telesar/host/can_host.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <future>
#include <stdexcept>

#include "can_host_detail.hpp"

namespace telesar::host {

using namespace detail;

void CanHost::start(double rate_hz, int priority, int cpu, bool lock_memory) {
  if (running()) throw std::runtime_error("CanHost.start: already running; stop() first");
  if (!std::isfinite(rate_hz) || rate_hz <= 0 || rate_hz > 100000)
    throw std::invalid_argument("rate_hz must be in (0, 100000] Hz, got " + std::to_string(rate_hz));
  if (priority < 0 || priority > 99) throw std::invalid_argument("priority must be 0 (none) or 1..99 (SCHED_FIFO)");
  if (cpu < -1) throw std::invalid_argument("cpu must be -1 (any) or a CPU index");
  if (thread_.joinable()) thread_.join();
  realtime_ = RealtimeReport{};
  realtime_.priority = priority, realtime_.cpu = cpu, realtime_.lock_memory = lock_memory;
  if (lock_memory) {
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) realtime_.lock_granted = true;
    else realtime_.lock_error = std::strerror(errno);
  }
  if (epoch_ns_ < 0) epoch_ns_ = now_ns();
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
  stop_flag_.store(false);
  running_.store(true, std::memory_order_release);
  std::promise<void> ready;
  std::future<void> applied = ready.get_future();
  thread_ = std::thread([this, period_ns, ready = std::move(ready)]() mutable {
    schedule();
    ready.set_value();
    run(period_ns);
  });
  applied.wait();
}

// The scheduling of the calling (loop) thread, each only when asked; the outcome reported.
void CanHost::schedule() {
  if (realtime_.priority > 0) {
    sched_param sp{};
    sp.sched_priority = realtime_.priority;
    const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    realtime_.priority_granted = e == 0;
    if (e) realtime_.priority_error = std::strerror(e);
  }
  if (realtime_.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(realtime_.cpu, &set);
    const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    realtime_.cpu_granted = e == 0;
    if (e) realtime_.cpu_error = std::strerror(e);
  }
}

void CanHost::stop() {
  stop_flag_.store(true);
  if (thread_.joinable()) thread_.join();
  running_.store(false, std::memory_order_release);
}

void CanHost::run(std::int64_t period_ns) {
  std::int64_t next = now_ns();
  while (!stop_flag_.load(std::memory_order_relaxed)) {
    next += period_ns;
    timespec ts{static_cast<time_t>(next / 1000000000LL), static_cast<long>(next % 1000000000LL)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    const std::int64_t wake = now_ns();
    const double lateness = static_cast<double>(wake - next) * 1e-9;
    const std::uint32_t overrun = lateness > supervisor_.limits().overrun_time ? kOverrun : 0u;
    step(static_cast<double>(wake - epoch_ns_) * 1e-9, lateness, overrun);
    // Missed deadlines are not made up in a burst: the next one is a period from now.
    if (wake - next > period_ns) next = wake;
  }
}

}  // namespace telesar::host
