#include "telesar/link_channel.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace telesar {

Channel::Channel(const ChannelSettings& s) : settings_(s), state_(s.seed) {
  auto finite_at_least_0 = [](double x) { return std::isfinite(x) && x >= 0.0; };
  if (!finite_at_least_0(s.delay) || !finite_at_least_0(s.jitter))
    throw std::invalid_argument("Channel: delay and jitter must be finite and >= 0 [s]");
  if (!(s.loss >= 0.0 && s.loss < 1.0) || !(s.duplicate >= 0.0 && s.duplicate < 1.0))
    throw std::invalid_argument("Channel: loss and duplicate must be probabilities in [0, 1)");
  if (!(s.rate > 0.0 && s.rate <= 1.0)) throw std::invalid_argument("Channel: rate must be in (0, 1]");
  if (s.capacity < 1) throw std::invalid_argument("Channel: capacity must be >= 1");
  pool_.resize(static_cast<std::size_t>(s.capacity));
  free_.reserve(pool_.size());
  heap_.reserve(pool_.size());
  for (int i = s.capacity - 1; i >= 0; --i) free_.push_back(i);
}

double Channel::uniform() {
  // splitmix64 (Steele, Lea, Flood 2014): 53 bits of the mixed state.
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

bool Channel::later(int a, int b) const {
  const Slot &x = pool_[static_cast<std::size_t>(a)], &y = pool_[static_cast<std::size_t>(b)];
  return x.arrive > y.arrive || (x.arrive == y.arrive && x.order > y.order);
}

void Channel::schedule(const std::uint8_t* data, int size, double arrive) {
  if (free_.empty()) {
    ++stats_.overflowed;
    return;
  }
  const int i = free_.back();
  free_.pop_back();
  Slot& slot = pool_[static_cast<std::size_t>(i)];
  slot.arrive = arrive, slot.order = next_order_++, slot.size = size;
  std::memcpy(slot.data.data(), data, static_cast<std::size_t>(size));
  heap_.push_back(i);
  std::push_heap(heap_.begin(), heap_.end(), [this](int a, int b) { return later(a, b); });
}

void Channel::send(const std::uint8_t* data, int size, double t) {
  if (size < 0 || size > kMaxDatagram) throw std::invalid_argument("Channel.send: a datagram of 0..512 bytes");
  if (!std::isfinite(t)) throw std::invalid_argument("Channel.send: t must be finite");
  ++stats_.offered;
  // The slower sender: rate of the offered datagrams, evenly spread.
  credit_ += settings_.rate;
  if (credit_ < 1.0 - 1e-12) return;
  credit_ -= 1.0;
  ++stats_.sent;
  // Four draws per sent datagram, whatever the settings.
  const double u_loss = uniform(), u_latency = uniform(), u_dup = uniform(), u_dup_latency = uniform();
  const ChannelSettings& s = settings_;
  auto latency = [&s](double u) { return std::max(0.0, s.delay + s.jitter * (2.0 * u - 1.0)); };
  if (u_loss < s.loss) {
    ++stats_.lost;
    return;
  }
  schedule(data, size, t + latency(u_latency));
  if (u_dup < s.duplicate) {
    ++stats_.duplicated;
    schedule(data, size, t + latency(u_dup_latency));
  }
}

bool Channel::receive(double t, std::uint8_t* out, int& size) {
  if (heap_.empty() || pool_[static_cast<std::size_t>(heap_.front())].arrive > t) return false;
  std::pop_heap(heap_.begin(), heap_.end(), [this](int a, int b) { return later(a, b); });
  const int i = heap_.back();
  heap_.pop_back();
  const Slot& slot = pool_[static_cast<std::size_t>(i)];
  size = slot.size;
  std::memcpy(out, slot.data.data(), static_cast<std::size_t>(size));
  free_.push_back(i);
  ++stats_.delivered;
  return true;
}

}  // namespace telesar
