// CAN frame I/O over a file descriptor: a SocketCAN raw socket, or anything
// that carries Linux `struct can_frame` (16 bytes, CAN_MTU) and, if asked,
// `struct canfd_frame` (72 bytes, CANFD_MTU) one per message (a socketpair of
// AF_UNIX, SOCK_SEQPACKET keeps the message boundaries: how it is tested).
//
// Non-blocking: read_all() drains what is queued now, write() never waits.
// Error frames (CAN_ERR_FLAG) are counted, never returned; CAN_ERR_BUSOFF is
// latched in bus_off(). Messages of a wrong length are counted as malformed.
// The port does not own its descriptor (close it yourself).
#pragma once

#include <array>

#include <linux/can.h>
#include <sys/socket.h>

#include <cstdint>
#include <string>

namespace telesar::host {

// One frame: a classical frame is a canfd_frame with len <= 8 (same layout).
using Frame = canfd_frame;

// Counters of one port since construction.
struct PortStats {
  std::int64_t rx = 0;            // frames returned by read_all
  std::int64_t tx = 0;            // frames written
  std::int64_t tx_failed = 0;     // writes refused (queue full, peer gone, ...)
  std::int64_t error_frames = 0;  // CAN_ERR_FLAG frames
  std::int64_t malformed = 0;     // messages of a wrong length, or len > 8 in a classical frame
  std::int64_t read_errors = 0;   // recv failures other than EAGAIN, end of file included
};

class CanPort {
 public:
  // fd: a socket carrying can_frame messages (and canfd_frame ones if fd_frames).
  explicit CanPort(int fd, bool fd_frames = false);

  // Up to capacity frames queued now (recvmmsg with MSG_DONTWAIT, a batch per
  // system call, until EAGAIN or capacity); error frames and malformed messages
  // are counted and skipped.
  int read_all(Frame* out, int capacity);

  // Sends one frame (classical when len <= 8 and not an FD port's FD frame);
  // false if the descriptor refused it (counted in tx_failed).
  bool write(const Frame& frame);

  // Queues a frame for flush() (at most kBatch: beyond, flushed first), and sends
  // the queue in order with one sendmmsg; returns the frames sent.
  void queue(const Frame& frame);
  int flush();

  static constexpr int kBatch = 64;

  int fd() const { return fd_; }
  bool fd_frames() const { return fd_frames_; }
  bool bus_off() const { return bus_off_; }  // a CAN_ERR_BUSOFF error frame was received
  const PortStats& stats() const { return stats_; }

 private:
  bool sendable(const Frame& frame, std::size_t& size);
  bool keep(const Frame& f, const mmsghdr& msg);  // a data frame (else counted)

  int fd_;
  bool fd_frames_;
  bool bus_off_ = false;
  PortStats stats_;
  std::array<Frame, kBatch> out_{};
  std::array<std::size_t, kBatch> out_size_{};
  int queued_ = 0;
  // recvmmsg / sendmmsg headers, kept so that a tick does not clear them (pointers set per call).
  std::array<mmsghdr, kBatch> rx_msgs_{}, tx_msgs_{};
  std::array<iovec, kBatch> rx_iov_{}, tx_iov_{};
};

// A classical data frame (standard 11-bit id), data copied (len <= 8).
Frame make_frame(std::uint32_t can_id, const std::uint8_t* data, int len);

// A raw SocketCAN socket bound to ifname (e.g. "can0"), non-blocking, with
// CAN_RAW_FD_FRAMES if fd_frames, and bus-off / controller / protocol error
// frames delivered. Throws std::runtime_error saying which call failed and why
// (e.g. "SocketCAN is not available: socket(PF_CAN) failed: ...").
int open_socketcan(const std::string& ifname, bool fd_frames = false);

}  // namespace telesar::host
