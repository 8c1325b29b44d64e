#pragma once
// hal::CanBus over a Linux SocketCAN raw socket (classic CAN frames).
//
// - Non-blocking socket; kernel receive filters (CAN_RAW_FILTER) for exactly the 11-bit ids in
//   SocketCanOptions::rx_ids (empty = everything); error frames (CAN_RAW_ERR_FILTER) are always
//   enabled and never reach the caller: they update state() via map_error_frame().
// - Receive timestamps from the kernel (SO_TIMESTAMPNS, CLOCK_REALTIME) are converted to
//   CLOCK_MONOTONIC, the HAL clock's time base, at receive time. Kernel receive-queue overflows
//   (SO_RXQ_OVFL) are counted in rx_dropped.
// - send(): ENOBUFS / EAGAIN are retried at most send_retries times without sleeping, then the
//   frame is dropped (tx_queue_full counts full-queue events, tx_dropped the frames given up)
//   and queue_full is returned; the caller (safety monitor) decides what repeated loss means.
//   In bus_off or down no write is attempted.
// - ENETDOWN / ENXIO on send or receive set state() to down. poll_link() (call it at a modest
//   rate, e.g. every tick: one ioctl) checks IFF_UP|IFF_RUNNING and brings a down bus back to
//   error_active once the link is up again. Every state change is recorded as a BusEvent for
//   the loop thread to log (next_event()); recovery from bus-off needs an explicit
//   restart frame from the controller (CAN_ERR_RESTARTED) or reset_bus_off().
// Threads: send() may be called from a second thread (a watchdog's emergency stop): write() on a
// raw socket is thread-safe and the counters are atomics. receive(), poll_link(), next_event()
// and reset_bus_off() belong to one thread (the loop). No allocation after open().
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hal/can_bus.hpp"

namespace tandem::socketcan {

struct SocketCanOptions {
  std::string interface = "vcan0";
  std::vector<std::uint32_t> rx_ids;  // 11-bit ids to receive; empty = all
  int send_retries = 3;               // extra write() attempts on ENOBUFS/EAGAIN
  int rcvbuf_bytes = 0;               // SO_RCVBUF; 0 = kernel default
  bool receive_own = false;           // CAN_RAW_RECV_OWN_MSGS
  // Error (and foreign) frames one receive() consumes at most before it returns "nothing now":
  // an error-frame storm must not keep one call, and so one tick, busy. The rest is read by the
  // next call; each stop is counted (error_budget_hits).
  int max_skipped_per_receive = 32;
};

enum class BusEventKind : std::uint8_t { state_changed, link_down, link_up, rx_overflow };
struct BusEvent {
  BusEventKind kind = BusEventKind::state_changed;
  hal::BusState from = hal::BusState::error_active;
  hal::BusState to = hal::BusState::error_active;
  std::uint32_t error_class = 0;  // the error frame's class bits (state_changed from a frame)
  std::int64_t time_ns = 0;       // CLOCK_MONOTONIC
};
const char* to_string(BusEventKind k);

class SocketCanBus final : public hal::CanBus {
 public:
  // nullptr with `error` naming the interface, the failing call and errno text.
  static std::unique_ptr<SocketCanBus> open(const SocketCanOptions& options, std::string& error);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  hal::SendResult send(const hal::CanFrame& frame) override;
  bool receive(hal::CanFrame& out) override;
  hal::BusState state() const override { return state_.load(std::memory_order_acquire); }
  hal::BusCounters counters() const override;

  // Link check (see above); returns true while the link is up.
  bool poll_link();
  // Operator-commanded recovery from bus-off (after the controller was restarted, e.g. by
  // `ip link set can0 type can restart`): back to error_active, recorded as an event.
  void reset_bus_off();
  bool next_event(BusEvent& out);
  std::uint64_t events_lost() const { return events_lost_; }

  int fd() const { return fd_; }  // for poll() in a process that waits for frames
  const std::string& interface() const { return interface_; }

 private:
  SocketCanBus(int fd, std::string interface, int retries);
  void set_state(hal::BusState to, BusEventKind kind, std::uint32_t error_class);
  void push_event(const BusEvent& e);
  void handle_error_frame(const hal::CanFrame& f);

  int fd_;
  std::string interface_;
  int retries_;
  std::atomic<hal::BusState> state_{hal::BusState::error_active};
  hal::BusState reported_ = hal::BusState::error_active;  // the last event's `to` (loop thread)
  std::atomic<std::uint64_t> tx_frames_{0}, tx_dropped_{0}, tx_queue_full_{0};
  std::uint64_t rx_frames_ = 0, rx_dropped_ = 0, error_frames_ = 0, error_budget_hits_ = 0;
  int max_skipped_ = 32;
  std::uint32_t last_ovfl_ = 0;
  bool ovfl_seen_ = false;

  static constexpr std::uint32_t kEvents = 64;
  BusEvent events_[kEvents];
  std::uint32_t ev_head_ = 0, ev_tail_ = 0;
  std::uint64_t events_lost_ = 0;
};

}  // namespace tandem::socketcan
