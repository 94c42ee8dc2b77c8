#include "telesar/host/datagram_port.hpp"

#include <algorithm>

namespace telesar::host {

template <typename Receiver>
int DatagramPort::read(int fd, Receiver& receiver, int max_per_poll, double now) {
  int read = 0;
  while (read < max_per_poll) {
    const int want = std::min(kBatch, max_per_poll - read);
    for (int k = 0; k < want; ++k) {
      iov_[k] = {buffers_[k].data(), buffers_[k].size()};
      msgs_[k].msg_hdr.msg_iov = &iov_[k];
      msgs_[k].msg_hdr.msg_iovlen = 1;
    }
    const int got = recvmmsg(fd, msgs_.data(), static_cast<unsigned>(want), MSG_DONTWAIT, nullptr);
    if (got <= 0) break;  // EAGAIN: nothing more (other errors, e.g. a refused send's: nothing to read)
    for (int k = 0; k < got; ++k) receiver.consider(buffers_[k].data(), static_cast<int>(msgs_[k].msg_len), now);
    read += got;
    if (got < want) break;  // drained
  }
  return read;
}

int DatagramPort::poll(int fd, MasterReceiver& receiver, double now) {
  return read(fd, receiver, receiver.limits().max_per_poll, now);
}

int DatagramPort::poll(int fd, LinkReceiver& receiver, double now) {
  return read(fd, receiver, receiver.limits().max_per_poll, now);
}

}  // namespace telesar::host
