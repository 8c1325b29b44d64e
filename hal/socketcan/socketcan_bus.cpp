#include "hal/socketcan/socketcan_bus.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "hal/socketcan/error_frame.hpp"

namespace tandem::socketcan {

using hal::BusState;
using hal::CanFrame;
using hal::SendResult;

namespace {

std::int64_t clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string fail(const std::string& iface, const char* what, int err) {
  return "socketcan " + iface + ": " + what + ": " + std::strerror(err) + " (errno " +
         std::to_string(err) + ")";
}

bool link_gone(int err) { return err == ENETDOWN || err == ENXIO || err == ENODEV; }

}  // namespace

const char* to_string(BusEventKind k) {
  switch (k) {
    case BusEventKind::state_changed: return "state_changed";
    case BusEventKind::link_down: return "link_down";
    case BusEventKind::link_up: return "link_up";
    case BusEventKind::rx_overflow: return "rx_overflow";
  }
  return "unknown";
}

std::unique_ptr<SocketCanBus> SocketCanBus::open(const SocketCanOptions& o, std::string& error) {
  if (o.interface.empty() || o.interface.size() >= IFNAMSIZ) {
    error = "socketcan: interface name \"" + o.interface + "\": expected 1.." +
            std::to_string(IFNAMSIZ - 1) + " characters";
    return nullptr;
  }
  if (o.send_retries < 0 || o.send_retries > 100) {
    error = "socketcan " + o.interface + ": send_retries " + std::to_string(o.send_retries) +
            ": expected 0..100";
    return nullptr;
  }
  for (std::uint32_t id : o.rx_ids) {
    if (id > CAN_SFF_MASK) {
      error = "socketcan " + o.interface + ": receive filter id " + std::to_string(id) +
              ": expected an 11-bit id (0..2047)";
      return nullptr;
    }
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int err = errno;
    error = fail(o.interface, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", err);
    if (err == EAFNOSUPPORT) error += "; this kernel has no CAN support (modprobe can-raw)";
    return nullptr;
  }
  auto close_with = [&](const char* what) {
    const int err = errno;
    error = fail(o.interface, what, err);
    ::close(fd);
    return nullptr;
  };
  const unsigned ifindex = if_nametoindex(o.interface.c_str());
  if (ifindex == 0) return close_with("if_nametoindex (no such interface?)");

  if (!o.rx_ids.empty()) {
    std::vector<can_filter> filters;
    for (std::uint32_t id : o.rx_ids) {
      // Exact standard-frame match: extended and RTR frames with the same bits are rejected.
      filters.push_back(can_filter{id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
    }
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
      return close_with("setsockopt(CAN_RAW_FILTER)");
    }
  }
  const can_err_mask_t err_mask = CAN_ERR_MASK;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) != 0) {
    return close_with("setsockopt(CAN_RAW_ERR_FILTER)");
  }
  const int own = o.receive_own ? 1 : 0;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof(own)) != 0) {
    return close_with("setsockopt(CAN_RAW_RECV_OWN_MSGS)");
  }
  const int one = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof(one)) != 0) {
    return close_with("setsockopt(SO_TIMESTAMPNS)");
  }
  if (::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof(one)) != 0) {
    return close_with("setsockopt(SO_RXQ_OVFL)");
  }
  if (o.rcvbuf_bytes > 0 &&
      ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &o.rcvbuf_bytes, sizeof(o.rcvbuf_bytes)) != 0) {
    return close_with("setsockopt(SO_RCVBUF)");
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(ifindex);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    return close_with("bind");
  }
  auto bus = std::unique_ptr<SocketCanBus>(
      new SocketCanBus(fd, o.interface, o.send_retries));
  bus->max_skipped_ = o.max_skipped_per_receive < 1 ? 1 : o.max_skipped_per_receive;
  if (!bus->poll_link()) {
    error = "socketcan " + o.interface + ": interface is down (expected IFF_UP and IFF_RUNNING;"
            " ip link set " + o.interface + " up)";
    return nullptr;
  }
  return bus;
}

SocketCanBus::SocketCanBus(int fd, std::string interface, int retries)
    : fd_(fd), interface_(std::move(interface)), retries_(retries) {}

SocketCanBus::~SocketCanBus() { ::close(fd_); }

SendResult SocketCanBus::send(const CanFrame& frame) {
  const BusState s = state();
  if (s == BusState::bus_off) return SendResult::bus_off;
  if (s == BusState::down) return SendResult::failed;
  if (frame.len > CAN_MAX_DLEN) return SendResult::failed;
  can_frame k{};
  k.can_id = frame.id;
  k.len = frame.len;
  std::memcpy(k.data, frame.data, frame.len);
  bool counted_full = false;
  for (int attempt = 0; attempt <= retries_; ++attempt) {
    const ssize_t n = ::write(fd_, &k, sizeof(k));
    if (n == static_cast<ssize_t>(sizeof(k))) {
      tx_frames_.fetch_add(1, std::memory_order_relaxed);
      return SendResult::sent;
    }
    const int err = n < 0 ? errno : EIO;
    if (err == EINTR) continue;
    if (err == ENOBUFS || err == EAGAIN) {
      if (!counted_full) tx_queue_full_.fetch_add(1, std::memory_order_relaxed);
      counted_full = true;
      continue;
    }
    if (link_gone(err)) {
      // The loop thread records the event on its next poll_link(); only the state is shared.
      state_.store(BusState::down, std::memory_order_release);
    }
    tx_dropped_.fetch_add(1, std::memory_order_relaxed);
    return SendResult::failed;
  }
  tx_dropped_.fetch_add(1, std::memory_order_relaxed);
  return SendResult::queue_full;
}

bool SocketCanBus::receive(CanFrame& out) {
  for (int skipped = 0;; ++skipped) {
    if (skipped >= max_skipped_) {
      ++error_budget_hits_;
      return false;
    }
    can_frame k{};
    iovec iov{&k, sizeof(k)};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      if (link_gone(err) && reported_ != BusState::down)
        set_state(BusState::down, BusEventKind::link_down, 0);
      return false;
    }
    if (n != static_cast<ssize_t>(sizeof(k))) continue;  // CAN FD or truncated: not ours
    std::int64_t stamp = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        const std::int64_t real = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
        // Realtime -> monotonic with the offset of this instant (both via the vDSO).
        stamp = real - (clock_ns(CLOCK_REALTIME) - clock_ns(CLOCK_MONOTONIC));
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        if (ovfl_seen_ && drops != last_ovfl_) {
          rx_dropped_ += drops - last_ovfl_;
          BusEvent e;
          e.kind = BusEventKind::rx_overflow;
          e.from = e.to = state();
          e.time_ns = clock_ns(CLOCK_MONOTONIC);
          push_event(e);
        } else if (!ovfl_seen_) {
          rx_dropped_ += drops;
        }
        ovfl_seen_ = true;
        last_ovfl_ = drops;
      }
    }
    CanFrame f;
    f.id = k.can_id;
    f.len = k.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : k.len;
    std::memcpy(f.data, k.data, f.len);
    f.stamp_ns = stamp != 0 ? stamp : clock_ns(CLOCK_MONOTONIC);
    if ((f.id & CanFrame::kErrFlag) != 0) {
      handle_error_frame(f);
      continue;
    }
    ++rx_frames_;
    out = f;
    return true;
  }
}

void SocketCanBus::handle_error_frame(const CanFrame& f) {
  ++error_frames_;
  const ErrorFrameEffect e = map_error_frame(f, state());
  if (e.rx_overflow) ++rx_dropped_;
  if (e.valid && e.state != state()) {
    set_state(e.state, BusEventKind::state_changed, f.id & kErrMask);
  }
}

bool SocketCanBus::poll_link() {
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, interface_.c_str(), interface_.size() + 1);
  bool up = false;
  if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) == 0) {
    const unsigned flags = static_cast<unsigned short>(ifr.ifr_flags);
    up = (flags & IFF_UP) != 0 && (flags & IFF_RUNNING) != 0;
  }
  // Decided on what the events have reported, not on state_: a send() from another thread (the
  // watchdog) or earlier in this tick may have marked the link down without an event, and the
  // link_down must still be recorded, also when the link came back before this poll.
  if (!up && reported_ != BusState::down) {
    set_state(BusState::down, BusEventKind::link_down, 0);
  } else if (up && reported_ != BusState::down && state() == BusState::down) {
    set_state(BusState::down, BusEventKind::link_down, 0);  // down and up within one poll
    set_state(BusState::error_active, BusEventKind::link_up, 0);
  } else if (up && reported_ == BusState::down) {
    set_state(BusState::error_active, BusEventKind::link_up, 0);
  }
  return up;
}

void SocketCanBus::reset_bus_off() {
  if (state() == BusState::bus_off) set_state(BusState::error_active, BusEventKind::state_changed, 0);
}

void SocketCanBus::set_state(BusState to, BusEventKind kind, std::uint32_t error_class) {
  BusEvent e;
  e.kind = kind;
  e.from = reported_;
  e.to = to;
  reported_ = to;
  e.error_class = error_class;
  e.time_ns = clock_ns(CLOCK_MONOTONIC);
  state_.store(to, std::memory_order_release);
  push_event(e);
}

void SocketCanBus::push_event(const BusEvent& e) {
  if (ev_head_ - ev_tail_ == kEvents) {
    ++events_lost_;
    return;
  }
  events_[ev_head_ % kEvents] = e;
  ++ev_head_;
}

bool SocketCanBus::next_event(BusEvent& out) {
  if (ev_tail_ == ev_head_) return false;
  out = events_[ev_tail_ % kEvents];
  ++ev_tail_;
  return true;
}

hal::BusCounters SocketCanBus::counters() const {
  hal::BusCounters c;
  c.tx_frames = tx_frames_.load(std::memory_order_relaxed);
  c.tx_dropped = tx_dropped_.load(std::memory_order_relaxed);
  c.tx_queue_full = tx_queue_full_.load(std::memory_order_relaxed);
  c.rx_frames = rx_frames_;
  c.rx_dropped = rx_dropped_;
  c.error_frames = error_frames_;
  c.error_budget_hits = error_budget_hits_;
  return c;
}

}  // namespace tandem::socketcan
