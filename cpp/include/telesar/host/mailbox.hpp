// Single-writer / single-reader mailbox of the latest value (a triple buffer):
// the writer publishes whole values, the reader takes the newest at its own
// pace. Lock-free and wait-free on both sides; no allocation after construction.
#pragma once

#include <atomic>
#include <cstdint>

namespace telesar::host {

template <typename T>
class Mailbox {
 public:
  // The writer's slot: fill it, then publish().
  T& back() { return slots_[back_]; }

  // Makes back() the newest value; the writer gets the spare slot.
  void publish() {
    const std::uint8_t old = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
  }

  // Reader: true (and front() is the newest) if a value was published since the last take.
  bool take() {
    if (!(middle_.load(std::memory_order_relaxed) & kFresh)) return false;
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    return true;
  }
  const T& front() const { return slots_[front_]; }

 private:
  static constexpr std::uint8_t kFresh = 0x4, kIndex = 0x3;
  T slots_[3]{};
  std::uint8_t back_ = 0, front_ = 1;
  std::atomic<std::uint8_t> middle_{2};
};

}  // namespace telesar::host
