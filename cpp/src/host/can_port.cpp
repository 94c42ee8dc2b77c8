#include "telesar/host/can_port.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace telesar::host {

CanPort::CanPort(int fd, bool fd_frames) : fd_(fd), fd_frames_(fd_frames) {
  if (fd < 0) throw std::invalid_argument("CanPort: invalid file descriptor " + std::to_string(fd));
}

int CanPort::read_all(Frame* out, int capacity) {
  int n = 0;
  while (n < capacity) {
    Frame& f = out[n];
    // One message per recv; a longer one is truncated (MSG_TRUNC reports its size).
    const ssize_t got = ::recv(fd_, &f, sizeof(Frame), MSG_DONTWAIT | MSG_TRUNC);
    if (got < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) ++stats_.read_errors;
      if (errno == EINTR) continue;
      break;
    }
    if (got == 0) {  // end of file: the peer closed
      ++stats_.read_errors;
      break;
    }
    const bool classical = got == static_cast<ssize_t>(CAN_MTU) && f.len <= CAN_MAX_DLEN;
    const bool fd_frame = fd_frames_ && got == static_cast<ssize_t>(CANFD_MTU) && f.len <= CANFD_MAX_DLEN;
    if (!classical && !fd_frame) {
      ++stats_.malformed;
      continue;
    }
    if (f.can_id & CAN_ERR_FLAG) {
      ++stats_.error_frames;
      if (f.can_id & CAN_ERR_BUSOFF) bus_off_ = true;
      continue;
    }
    ++stats_.rx;
    ++n;
  }
  return n;
}

bool CanPort::write(const Frame& frame) {
  const bool fd_frame = fd_frames_ && (frame.len > CAN_MAX_DLEN || (frame.flags & CANFD_FDF));
  if (!fd_frame && frame.len > CAN_MAX_DLEN) {
    ++stats_.tx_failed;
    return false;
  }
  const size_t size = fd_frame ? CANFD_MTU : CAN_MTU;
  const ssize_t sent = ::send(fd_, &frame, size, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (sent != static_cast<ssize_t>(size)) {
    ++stats_.tx_failed;
    return false;
  }
  ++stats_.tx;
  return true;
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
