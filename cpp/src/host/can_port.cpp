#include "telesar/host/can_port.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace telesar::host {

CanPort::CanPort(int fd, bool fd_frames) : fd_(fd), fd_frames_(fd_frames) {
  if (fd < 0) throw std::invalid_argument("CanPort: invalid file descriptor " + std::to_string(fd));
}

int CanPort::read_all(Frame* out, int capacity) {
  int n = 0;
  std::array<mmsghdr, kBatch>& msgs = rx_msgs_;  // no name, no control: zeroed once
  std::array<iovec, kBatch>& iov = rx_iov_;
  while (n < capacity) {
    // One batch: each message into the next free slot of out (a longer one is truncated).
    const int want = std::min(kBatch, capacity - n);
    for (int k = 0; k < want; ++k) {
      iov[k] = {&out[n + k], sizeof(Frame)};
      msgs[k].msg_hdr.msg_iov = &iov[k];
      msgs[k].msg_hdr.msg_iovlen = 1;
    }
    const int got = ::recvmmsg(fd_, msgs.data(), static_cast<unsigned>(want), MSG_DONTWAIT, nullptr);
    if (got < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) ++stats_.read_errors;
      break;
    }
    if (got == 0) break;
    // Keep the good frames, compacted at the front of the batch.
    int kept = 0;
    for (int k = 0; k < got; ++k) {
      if (!keep(out[n + k], msgs[k])) continue;
      if (kept != k) out[n + kept] = out[n + k];
      ++kept;
    }
    n += kept;
    if (got < want) break;  // drained
  }
  return n;
}

// A received message: a data frame to keep (counted), or an empty message (the peer closed),
// a malformed one or an error frame (each counted; bus-off noted).
bool CanPort::keep(const Frame& f, const mmsghdr& msg) {
  const std::size_t len = msg.msg_len;
  const bool truncated = msg.msg_hdr.msg_flags & MSG_TRUNC;
  if (len == 0) {  // an empty message: the peer closed (end of file)
    ++stats_.read_errors;
    return false;
  }
  const bool classical = !truncated && len == CAN_MTU && f.len <= CAN_MAX_DLEN;
  const bool fd_frame = !truncated && fd_frames_ && len == CANFD_MTU && f.len <= CANFD_MAX_DLEN;
  if (!classical && !fd_frame) {
    ++stats_.malformed;
    return false;
  }
  if (f.can_id & CAN_ERR_FLAG) {
    ++stats_.error_frames;
    if (f.can_id & CAN_ERR_BUSOFF) bus_off_ = true;
    return false;
  }
  ++stats_.rx;
  return true;
}

bool CanPort::sendable(const Frame& frame, std::size_t& size) {
  const bool fd_frame = fd_frames_ && (frame.len > CAN_MAX_DLEN || (frame.flags & CANFD_FDF));
  if (!fd_frame && frame.len > CAN_MAX_DLEN) {
    ++stats_.tx_failed;
    return false;
  }
  size = fd_frame ? CANFD_MTU : CAN_MTU;
  return true;
}

bool CanPort::write(const Frame& frame) {
  std::size_t size = 0;
  if (!sendable(frame, size)) return false;
  const ssize_t sent = ::send(fd_, &frame, size, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (sent != static_cast<ssize_t>(size)) {
    ++stats_.tx_failed;
    return false;
  }
  ++stats_.tx;
  return true;
}

void CanPort::queue(const Frame& frame) {
  std::size_t size = 0;
  if (!sendable(frame, size)) return;
  if (queued_ == kBatch) flush();
  out_[static_cast<std::size_t>(queued_)] = frame;
  out_size_[static_cast<std::size_t>(queued_)] = size;
  ++queued_;
}

int CanPort::flush() {
  std::array<mmsghdr, kBatch>& msgs = tx_msgs_;  // no name, no control: zeroed once
  std::array<iovec, kBatch>& iov = tx_iov_;
  for (int k = 0; k < queued_; ++k) {
    iov[k] = {&out_[static_cast<std::size_t>(k)], out_size_[static_cast<std::size_t>(k)]};
    msgs[k].msg_hdr.msg_iov = &iov[k];
    msgs[k].msg_hdr.msg_iovlen = 1;
  }
  int sent = 0;
  while (sent < queued_) {
    const int n =
        ::sendmmsg(fd_, msgs.data() + sent, static_cast<unsigned>(queued_ - sent), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the descriptor refused the rest (full, closed): counted below
    sent += n;
  }
  stats_.tx += sent;
  stats_.tx_failed += queued_ - sent;
  queued_ = 0;
  return sent;
}

Frame make_frame(std::uint32_t can_id, const std::uint8_t* data, int len) {
  Frame f;
  std::memset(&f, 0, sizeof f);
  f.can_id = can_id & CAN_SFF_MASK;
  f.len = static_cast<std::uint8_t>(len);
  if (len > 0) std::memcpy(f.data, data, static_cast<size_t>(len));
  return f;
}

namespace {
[[noreturn]] void fail(int fd, const std::string& what) {
  const int e = errno;
  if (fd >= 0) ::close(fd);
  throw std::runtime_error("SocketCAN is not available: " + what + " failed: " + std::strerror(e));
}
}  // namespace

int open_socketcan(const std::string& ifname, bool fd_frames) {
  if (ifname.empty() || ifname.size() >= IFNAMSIZ)
    throw std::invalid_argument("open_socketcan: interface name must have 1 to " + std::to_string(IFNAMSIZ - 1) +
                                " characters, got '" + ifname + "'");
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) fail(-1, "socket(PF_CAN)");
  if (fd_frames) {
    const int on = 1;
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0)
      fail(fd, "setsockopt(CAN_RAW_FD_FRAMES) on " + ifname);
  }
  // Bus-off, controller (error passive, overflow), protocol and restart errors.
  const can_err_mask_t errors = CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_RESTARTED | CAN_ERR_BUSERROR;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof errors) < 0)
    fail(fd, "setsockopt(CAN_RAW_ERR_FILTER) on " + ifname);
  const unsigned index = ::if_nametoindex(ifname.c_str());
  if (index == 0) fail(fd, "if_nametoindex(" + ifname + ")");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) fail(fd, "bind(" + ifname + ")");
  return fd;
}

}  // namespace telesar::host
