#pragma once
// In-memory CAN network: N endpoints, each a hal::CanBus. A frame sent by one endpoint reaches
// every other endpoint latency_ns later, in send order (send time, then a global sequence
// number), so a run is deterministic.
//
// Time: the network takes time from a hal::Clock (normally the SimClock) at each call; it is not
// a SimClock::Listener and needs no registration. Frames are "on the wire" from send() until
// their due time; they are delivered lazily when any endpoint calls send() or receive() at or
// after that time, with stamp_ns = due time. Flood frames are generated at their scheduled
// times on the same lazy path, so eager and lazy evaluation give the same order.
//
// Bounds (allocated at construction, nothing at run time): each endpoint has at most
// tx_capacity frames on the wire (send() then returns queue_full and counts tx_queue_full) and
// an rx queue of rx_capacity frames (overflow drops the new frame and counts rx_dropped).
//
// Faults: drop (every Nth matching frame and/or a seeded probability), corrupt (XOR one payload
// byte with a non-zero seeded value), flood (frames on given ids at a fixed period), and
// bus-off per endpoint (send() returns bus_off, nothing is delivered to it). Dropped frames
// count as sent for the sender (a lost frame on a real bus is invisible to it).
//
// Threads: every endpoint, pump() and the fault set-up belong to the simulation thread. The one
// exception is the injection port (make_injection_port()): ONE other thread (the watchdog) may
// post frames "as sent by endpoint E" into a lock-free single-producer ring. The bus takes them
// onto the wire on its own delivery path -- at the start of every pump(), receive() and send(),
// i.e. whenever anything observes simulated time -- with send time = the simulated time at which
// they are taken, then treats them exactly like frames E sent itself (faults, latency, order,
// E's tx counter). A poster therefore needs nothing from whoever drives the clock.
//
// What this means in lockstep: simulated time only moves inside SimClock::sleep_until_ns() on
// the loop thread. While the loop stalls, simulated time is frozen, so the drives cannot move
// and cannot act on anything either; a posted frame is on the bus (in the ring, counted by
// posted()) at once, and is taken, delivered latency_ns later and acted on as soon as simulated
// time moves again -- before any frame the loop sends afterwards. Nothing in the loop's own
// code has to forward it. With a paced clock (--realtime) the same holds, except that the
// drives only advance when the loop's sleep advances the simulation, as for every other frame.
#include <array>
#include <atomic>
#include <cstdint>
#include <vector>

#include "hal/can_bus.hpp"
#include "hal/clock.hpp"
#include "hal/sim/rng.hpp"
#include "hal/spsc_ring.hpp"

namespace tandem::sim {

struct SimCanBusConfig {
  std::int64_t latency_ns = 100'000;
  int max_endpoints = 8;
  std::size_t tx_capacity = 64;   // frames on the wire per endpoint
  std::size_t rx_capacity = 256;  // receive queue per endpoint
  // Injection ring; rounded up to a power of two. Room for the watchdog's whole stop (3 rounds
  // of 6 frames) while simulated time stands still in a stalled tick.
  std::size_t inject_capacity = 64;
  std::uint64_t seed = 1;
};

// Which frames a fault applies to: 11-bit id in [id_min, id_max].
struct IdRange {
  std::uint32_t id_min = 0x000;
  std::uint32_t id_max = 0x7FF;
  bool contains(std::uint32_t id) const { return id >= id_min && id <= id_max; }
};

struct LossFault {
  IdRange ids;
  std::uint32_t every_nth = 0;  // 0 = off; otherwise the Nth, 2Nth, ... matching frame
  double probability = 0.0;     // seeded, independent per matching frame
};

struct FloodFault {
  static constexpr int kMaxIds = 8;
  std::array<std::uint32_t, kMaxIds> ids{};
  int id_count = 0;  // ids are used in turn
  std::uint8_t len = 8;
  std::int64_t period_ns = 0;  // 0 = off
  std::int64_t start_ns = 0;
  std::int64_t stop_ns = INT64_MAX;
};

struct SimCanBusStats {
  std::uint64_t delivered = 0;  // frame copies put into rx queues
  std::uint64_t dropped_by_fault = 0;
  std::uint64_t corrupted = 0;
  std::uint64_t flooded = 0;
  std::uint64_t injected = 0;  // posted frames taken onto the wire (or lost to bus-off/drop)
};

class SimCanBus {
 public:
  class Endpoint final : public hal::CanBus {
   public:
    hal::SendResult send(const hal::CanFrame& frame) override;
    bool receive(hal::CanFrame& out) override;
    hal::BusState state() const override;
    hal::BusCounters counters() const override { return counters_; }
    int index() const { return index_; }

   private:
    friend class SimCanBus;
    SimCanBus* net_ = nullptr;
    int index_ = 0;
    std::vector<hal::CanFrame> rx_;  // ring
    std::size_t rx_head_ = 0;
    std::size_t rx_count_ = 0;
    std::size_t in_flight_ = 0;
    bool bus_off_ = false;
    hal::BusCounters counters_;
  };

  // The other thread's side of the injection ring, as a hal::CanBus so existing frame
  // builders (e.g. canopen's quick-stop/NMT helpers) can send through it. send() never blocks:
  // it returns queue_full when the ring is full. receive() never has anything; state() is
  // error_active because the sender's real state belongs to the simulation thread; counters()
  // are this port's own (tx_frames posted, tx_queue_full rejected).
  class InjectionPort final : public hal::CanBus {
   public:
    hal::SendResult send(const hal::CanFrame& frame) override;
    bool receive(hal::CanFrame& out) override;
    hal::BusState state() const override { return hal::BusState::error_active; }
    hal::BusCounters counters() const override;
    int sender() const { return sender_; }

   private:
    friend class SimCanBus;
    SimCanBus* net_ = nullptr;
    int sender_ = -1;
  };

  SimCanBus(const hal::Clock& clock, const SimCanBusConfig& config = {});
  SimCanBus(const SimCanBus&) = delete;
  SimCanBus& operator=(const SimCanBus&) = delete;

  // Set-up only; nullptr when max_endpoints are in use.
  Endpoint* add_endpoint();
  int endpoint_count() const { return endpoint_count_; }
  Endpoint& endpoint(int i) { return endpoints_[static_cast<std::size_t>(i)]; }

  void set_drop(const LossFault& f) {
    drop_ = f;
    drop_seen_ = 0;
  }
  void set_corrupt(const LossFault& f) {
    corrupt_ = f;
    corrupt_seen_ = 0;
  }
  // Set-up only: the port through which one other thread posts frames as sent by
  // endpoint_index. There is one port (one producer); nullptr on a second call or a bad index.
  InjectionPort* make_injection_port(int endpoint_index);
  // Any thread: frames accepted by the port so far, and posts refused because the ring was full.
  std::uint64_t posted() const { return posted_.load(std::memory_order_acquire); }
  std::uint64_t post_rejected() const { return post_rejected_.load(std::memory_order_acquire); }

  void set_flood(const FloodFault& f);
  void set_bus_off(int endpoint_index, bool off);
  void clear_faults();

  // Delivers everything due at clock.now_ns(); send/receive do this themselves.
  void pump();
  const SimCanBusStats& stats() const { return stats_; }
  const SimCanBusConfig& config() const { return config_; }

 private:
  struct WireFrame {
    std::int64_t due_ns = 0;
    int sender = 0;  // endpoint index, -1 for the flood generator
    bool injected = false;  // came through the injection port (its own in-flight budget)
    hal::CanFrame frame;
  };
  struct Posted {
    int sender = 0;
    hal::CanFrame frame;
  };

  hal::SendResult transmit(int sender, const hal::CanFrame& frame, std::int64_t now_ns);
  // Drop and corrupt faults, then onto the wire behind everything already there.
  void put_on_wire(int sender, bool injected, const hal::CanFrame& frame, std::int64_t now_ns);
  void take_injected(std::int64_t now_ns);
  void generate_flood(std::int64_t now_ns);
  void deliver_due(std::int64_t now_ns);
  bool hit(const LossFault& f, std::uint64_t& seen, std::uint32_t id);

  const hal::Clock& clock_;
  SimCanBusConfig config_;
  std::vector<Endpoint> endpoints_;
  int endpoint_count_ = 0;
  std::vector<WireFrame> wire_;  // ring, due times non-decreasing
  std::size_t wire_head_ = 0;
  std::size_t wire_count_ = 0;
  LossFault drop_{{}, 0, 0.0};
  LossFault corrupt_{{}, 0, 0.0};
  std::uint64_t drop_seen_ = 0;
  std::uint64_t corrupt_seen_ = 0;
  FloodFault flood_;
  std::int64_t next_flood_ns_ = 0;
  std::size_t flood_in_flight_ = 0;
  int flood_turn_ = 0;
  std::uint8_t flood_counter_ = 0;
  Rng rng_;
  SimCanBusStats stats_;
  // Injection: the ring is the only state shared between threads.
  hal::SpscRing<Posted> injected_;
  InjectionPort port_;
  std::size_t injected_in_flight_ = 0;
  std::atomic<std::uint64_t> posted_{0};
  std::atomic<std::uint64_t> post_rejected_{0};
};

}  // namespace tandem::sim
