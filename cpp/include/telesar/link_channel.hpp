// A network between the bilateral link's two ends, one direction: a constant delay, jitter
// (the latency uniform within delay +- jitter, clamped at 0: packets may reorder), loss,
// duplication and a rate mismatch (a sender slower than the control rate), seeded: the same
// datagrams arrive at the same times for the same seed and settings. Every sent datagram
// draws the same four numbers (loss, latency, duplication, the duplicate's latency) whatever
// the settings, so that one seed's jitter does not change with the loss. Datagrams wait in a
// fixed pool and arrive in order of arrival time (ties: in the order sent). No allocation
// after construction.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace telesar {

struct ChannelSettings {
  double delay = 0.0;      // [s] one way
  double jitter = 0.0;     // [s] half-width of the latency's uniform spread about the delay
  double loss = 0.0;       // probability in [0, 1) that a sent datagram is lost
  double duplicate = 0.0;  // probability in [0, 1) that it arrives twice
  double rate = 1.0;       // in (0, 1]: the fraction of offered datagrams sent (evenly spread)
  std::uint64_t seed = 0;
  int capacity = 4096;  // datagrams in flight; beyond it a datagram is dropped ("overflowed")
};

struct ChannelStats {
  long offered = 0;     // datagrams given to send()
  long sent = 0;        // of them, sent (the rest: the slower sender's skipped ticks)
  long lost = 0;        // sent, never to arrive
  long duplicated = 0;  // sent twice
  long delivered = 0;   // returned by receive()
  long overflowed = 0;  // dropped: the pool was full
};

class Channel {
 public:
  static constexpr int kMaxDatagram = 512;  // [bytes]
  // Throws std::invalid_argument on settings out of range or non-finite.
  explicit Channel(const ChannelSettings& settings);
  // Offers one datagram (size <= kMaxDatagram, else std::invalid_argument) sent at t [s].
  void send(const std::uint8_t* data, int size, double t);
  // The next datagram arrived by t [s] into out (kMaxDatagram bytes), its size in size; false
  // if none has.
  bool receive(double t, std::uint8_t* out, int& size);
  int in_flight() const { return static_cast<int>(heap_.size()); }
  const ChannelStats& stats() const { return stats_; }
  const ChannelSettings& settings() const { return settings_; }

 private:
  struct Slot {
    double arrive = 0.0;   // [s]
    std::uint64_t order = 0;
    int size = 0;
    std::array<std::uint8_t, kMaxDatagram> data{};
  };
  double uniform();  // [0, 1), splitmix64
  void schedule(const std::uint8_t* data, int size, double arrive);
  bool later(int a, int b) const;  // slot a arrives after slot b (the heap's order)

  ChannelSettings settings_;
  std::uint64_t state_;
  double credit_ = 0.0;  // the rate's accumulator
  std::uint64_t next_order_ = 0;
  std::vector<Slot> pool_;
  std::vector<int> free_, heap_;  // reserved to capacity: pushes never allocate
  ChannelStats stats_;
};

}  // namespace telesar
