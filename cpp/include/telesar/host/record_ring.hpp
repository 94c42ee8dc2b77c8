// The loop's per-tick records for Python: a lock-free single-producer /
// single-consumer ring of fixed capacity. The loop never blocks: a record
// that finds the ring full is dropped and counted.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>

#include "telesar/types.hpp"

namespace telesar::host {

// What one tick did (joint arrays: the first dof entries are used).
struct Record {
  std::int64_t tick = 0;       // ticks since the host was built, from 0
  double t = 0.0;              // [s] host clock: tick * dt (lockstep) or monotonic since first start
  double lateness = 0.0;       // [s] wake-up after the deadline (thread mode; 0 in lockstep)
  double work = 0.0;           // [s] the tick's work, sleep excluded
  double io = 0.0;             // [s] of work: the frame and datagram system calls (read, send)
  std::array<double, kMaxDof> q{}, qd{};  // [rad, rad/s] measured
  std::array<double, kMaxDof> tau_command{};   // [N m] sent (0 when braked)
  std::array<double, kMaxDof> tau_measured{};  // [N m] the drives' torque actual
  std::array<double, 6> wrench_S{};  // [N; N m] raw wrist reading, sensor axes
  std::array<double, 6> F_ext_WT{};  // [N; N m] external wrench on the tool, world
  std::array<double, 3> p_WT0{};     // [m] the impedance target's position, world (0 for gravity)
  double yaw_target = 0.0;           // [rad] the impedance target's q_joint0 (NaN for gravity)
  double swivel_estimate = 0.0;      // [rad] teleop: the elbow sensor's latest estimate (else NaN)
  // Teleop (HostTeleop::channels; NaN and 0 otherwise): the master's hand in the world [m],
  // the wrench it measured [N] (bilateral), the energy each side put into the link [J]
  // (translation, rotation), the packets accepted and rejected since the start.
  std::array<double, 3> p_master{}, F_master{};
  std::array<double, 2> E_in{}, E_in_master{};
  std::int64_t link_accepted = 0, link_rejected = 0;
  std::int32_t state = 0;            // supervisor: 0 running, 1 controlled stop, 2 disabled
  std::uint32_t active = 0, latched = 0;  // fault bits (safety.hpp)
  std::int32_t feedback_age = 0, sensor_age = 0;  // [ticks]
  std::int32_t rx_frames = 0;        // frames read this tick
  std::int64_t malformed = 0;        // malformed frames since start (all ports)
  // Per drive, as the host last read it: what a fault's report names (in any mode).
  std::array<std::uint16_t, kMaxDof> statusword{};      // CiA 402 statusword (Damiao: the state code)
  std::array<std::uint16_t, kMaxDof> emergency_code{};  // the last EMCY error code
  std::array<std::int32_t, kMaxDof> nmt{};              // NMT state (5: operational)
  std::array<std::uint8_t, kMaxDof> emergency{};        // an EMCY is active
};

// The ring of any trivially copyable record type R (the host's Record, the live simulation's).
template <typename R>
class Ring {
 public:
  // capacity is rounded up to a power of two (at least 2).
  explicit Ring(int capacity) {
    std::size_t c = 2;
    while (c < static_cast<std::size_t>(capacity)) c <<= 1;
    mask_ = c - 1;
    slots_.reset(new R[c]);
  }

  // Producer: the slot to fill, or nullptr when full (the record is dropped).
  R* claim() {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) > mask_) {
      drops_.fetch_add(1, std::memory_order_relaxed);
      return nullptr;
    }
    return &slots_[head & mask_];
  }
  void commit() { head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  // Consumer: copies up to n records into out; returns how many.
  std::size_t pop(R* out, std::size_t n) {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    const std::uint64_t head = head_.load(std::memory_order_acquire);
    std::size_t k = 0;
    for (; k < n && tail + k < head; ++k) out[k] = slots_[(tail + k) & mask_];
    tail_.store(tail + k, std::memory_order_release);
    return k;
  }
  std::size_t size() const {
    return static_cast<std::size_t>(head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire));
  }
  std::size_t capacity() const { return mask_ + 1; }
  std::int64_t drops() const { return drops_.load(std::memory_order_relaxed); }

 private:
  std::unique_ptr<R[]> slots_;
  std::size_t mask_ = 1;
  alignas(64) std::atomic<std::uint64_t> head_{0};
  alignas(64) std::atomic<std::uint64_t> tail_{0};
  std::atomic<std::int64_t> drops_{0};
};

using RecordRing = Ring<Record>;

}  // namespace telesar::host
