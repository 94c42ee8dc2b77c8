// The host's datagram reads: the master's stream and the bilateral link over a non-blocking
// UDP socket, into the core's receivers (which decode and check, and hold no socket).
#pragma once

#include <sys/socket.h>

#include <array>
#include <cstdint>

#include "telesar/bilateral_link.hpp"
#include "telesar/master_stream.hpp"

namespace telesar::host {

class DatagramPort {
 public:
  static constexpr int kBatch = 8;  // datagrams per recvmmsg

  // Reads at most the receiver's max_per_poll datagrams from fd, kBatch per recvmmsg (one
  // system call when one datagram waits), each considered at now [s]; returns how many.
  int poll(int fd, MasterReceiver& receiver, double now);
  int poll(int fd, LinkReceiver& receiver, double now);

 private:
  template <typename Receiver>
  int read(int fd, Receiver& receiver, int max_per_poll, double now);

  // Larger than a packet: an oversized datagram is seen as such.
  std::array<std::array<std::uint8_t, 2048>, kBatch> buffers_{};
  std::array<mmsghdr, kBatch> msgs_{};  // no name, no control: zeroed once
  std::array<iovec, kBatch> iov_{};
};

}  // namespace telesar::host
