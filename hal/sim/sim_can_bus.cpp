#include "hal/sim/sim_can_bus.hpp"

namespace tandem::sim {
namespace {
std::size_t round_up_pow2(std::size_t n) {
  std::size_t p = 1;
  while (p < n) p <<= 1U;
  return p;
}
}  // namespace

hal::SendResult SimCanBus::Endpoint::send(const hal::CanFrame& frame) {
  return net_->transmit(index_, frame, net_->clock_.now_ns());
}

bool SimCanBus::Endpoint::receive(hal::CanFrame& out) {
  net_->pump();
  if (rx_count_ == 0) return false;
  out = rx_[rx_head_];
  rx_head_ = (rx_head_ + 1) % rx_.size();
  --rx_count_;
  ++counters_.rx_frames;
  return true;
}

hal::BusState SimCanBus::Endpoint::state() const {
  return bus_off_ ? hal::BusState::bus_off : hal::BusState::error_active;
}

hal::SendResult SimCanBus::InjectionPort::send(const hal::CanFrame& frame) {
  if (frame.len > 8) return hal::SendResult::failed;
  if (!net_->injected_.try_push(Posted{sender_, frame})) {
    net_->post_rejected_.fetch_add(1, std::memory_order_acq_rel);
    return hal::SendResult::queue_full;
  }
  net_->posted_.fetch_add(1, std::memory_order_acq_rel);
  return hal::SendResult::sent;
}

bool SimCanBus::InjectionPort::receive(hal::CanFrame& out) {
  (void)out;
  return false;
}

hal::BusCounters SimCanBus::InjectionPort::counters() const {
  hal::BusCounters c;
  c.tx_frames = net_->posted();
  c.tx_queue_full = net_->post_rejected();
  return c;
}

SimCanBus::SimCanBus(const hal::Clock& clock, const SimCanBusConfig& config)
    : clock_(clock),
      config_(config),
      rng_(config.seed),
      injected_(round_up_pow2(config.inject_capacity < 1 ? 1 : config.inject_capacity)) {
  config_.inject_capacity = injected_.capacity();
  if (config_.max_endpoints < 1) config_.max_endpoints = 1;
  if (config_.tx_capacity < 1) config_.tx_capacity = 1;
  if (config_.rx_capacity < 1) config_.rx_capacity = 1;
  if (config_.latency_ns < 0) config_.latency_ns = 0;
  endpoints_.resize(static_cast<std::size_t>(config_.max_endpoints));
  for (std::size_t i = 0; i < endpoints_.size(); ++i) {
    endpoints_[i].net_ = this;
    endpoints_[i].index_ = static_cast<int>(i);
    endpoints_[i].rx_.resize(config_.rx_capacity);
  }
  // Every sender (and the flood generator) has at most tx_capacity frames on the wire.
  // Injected frames have their own budget, so a full sender queue cannot block the stop path.
  wire_.resize((endpoints_.size() + 1) * config_.tx_capacity + config_.inject_capacity);
  port_.net_ = this;
}

SimCanBus::InjectionPort* SimCanBus::make_injection_port(int endpoint_index) {
  if (port_.sender_ >= 0 || endpoint_index < 0 || endpoint_index >= endpoint_count_) return nullptr;
  port_.sender_ = endpoint_index;
  return &port_;
}

SimCanBus::Endpoint* SimCanBus::add_endpoint() {
  if (endpoint_count_ >= config_.max_endpoints) return nullptr;
  return &endpoints_[static_cast<std::size_t>(endpoint_count_++)];
}

void SimCanBus::set_flood(const FloodFault& f) {
  flood_ = f;
  if (flood_.id_count > FloodFault::kMaxIds) flood_.id_count = FloodFault::kMaxIds;
  if (flood_.len > 8) flood_.len = 8;
  const std::int64_t now = clock_.now_ns();
  next_flood_ns_ = f.start_ns > now ? f.start_ns : now;
  flood_turn_ = 0;
}

void SimCanBus::set_bus_off(int endpoint_index, bool off) {
  if (endpoint_index < 0 || endpoint_index >= endpoint_count_) return;
  Endpoint& e = endpoints_[static_cast<std::size_t>(endpoint_index)];
  e.bus_off_ = off;
  if (off) e.rx_count_ = 0;  // a controller going bus-off loses what it had buffered
}

void SimCanBus::clear_faults() {
  drop_ = LossFault{};
  corrupt_ = LossFault{};
  flood_.period_ns = 0;
  for (int i = 0; i < endpoint_count_; ++i)
    endpoints_[static_cast<std::size_t>(i)].bus_off_ = false;
}

bool SimCanBus::hit(const LossFault& f, std::uint64_t& seen, std::uint32_t id) {
  if (f.every_nth == 0 && !(f.probability > 0.0)) return false;
  if (!f.ids.contains(id & 0x1FFFFFFFU)) return false;
  ++seen;
  bool h = f.every_nth != 0 && seen % f.every_nth == 0;
  if (f.probability > 0.0) h = (rng_.uniform() < f.probability) || h;  // always draw: determinism
  return h;
}

void SimCanBus::pump() {
  const std::int64_t now = clock_.now_ns();
  // Flood first: its frames keep their scheduled (earlier) send times. Deliver before taking
  // posted frames, so the injection budget that delivery frees is usable at once.
  generate_flood(now);
  deliver_due(now);
  take_injected(now);
}

void SimCanBus::take_injected(std::int64_t now_ns) {
  Posted p;
  while (injected_in_flight_ < config_.inject_capacity && injected_.try_pop(p)) {
    ++stats_.injected;
    Endpoint& e = endpoints_[static_cast<std::size_t>(p.sender)];
    if (e.bus_off_) continue;  // as if E had sent it while bus-off: nothing goes out
    ++e.counters_.tx_frames;
    put_on_wire(p.sender, true, p.frame, now_ns);
  }
}

hal::SendResult SimCanBus::transmit(int sender, const hal::CanFrame& frame, std::int64_t now_ns) {
  generate_flood(now_ns);
  deliver_due(now_ns);
  take_injected(now_ns);
  Endpoint& e = endpoints_[static_cast<std::size_t>(sender)];
  if (e.bus_off_) return hal::SendResult::bus_off;
  if (frame.len > 8) return hal::SendResult::failed;
  if (e.in_flight_ >= config_.tx_capacity) {
    ++e.counters_.tx_queue_full;
    return hal::SendResult::queue_full;
  }
  ++e.counters_.tx_frames;
  put_on_wire(sender, false, frame, now_ns);
  return hal::SendResult::sent;
}

void SimCanBus::put_on_wire(int sender, bool injected, const hal::CanFrame& frame,
                            std::int64_t now_ns) {
  if (hit(drop_, drop_seen_, frame.id)) {
    ++stats_.dropped_by_fault;
    return;
  }
  WireFrame w{now_ns + config_.latency_ns, sender, injected, frame};
  w.frame.stamp_ns = 0;
  if (frame.len > 0 && hit(corrupt_, corrupt_seen_, frame.id)) {
    const std::uint64_t r = rng_.next_u64();
    const auto byte = static_cast<std::size_t>(r % frame.len);
    const auto mask = static_cast<std::uint8_t>(1U + ((r >> 8) % 255U));
    w.frame.data[byte] = static_cast<std::uint8_t>(w.frame.data[byte] ^ mask);
    ++stats_.corrupted;
  }
  wire_[(wire_head_ + wire_count_) % wire_.size()] = w;
  ++wire_count_;
  if (injected) {
    ++injected_in_flight_;
  } else {
    ++endpoints_[static_cast<std::size_t>(sender)].in_flight_;
  }
}

void SimCanBus::generate_flood(std::int64_t now_ns) {
  if (flood_.period_ns <= 0 || flood_.id_count <= 0) return;
  while (next_flood_ns_ <= now_ns && next_flood_ns_ < flood_.stop_ns) {
    if (flood_in_flight_ < config_.tx_capacity) {
      WireFrame w{next_flood_ns_ + config_.latency_ns, -1, false, {}};
      w.frame.id = flood_.ids[static_cast<std::size_t>(flood_turn_)];
      w.frame.len = flood_.len;
      for (std::uint8_t i = 0; i < w.frame.len; ++i) w.frame.data[i] = flood_counter_;
      ++flood_counter_;
      flood_turn_ = (flood_turn_ + 1) % flood_.id_count;
      wire_[(wire_head_ + wire_count_) % wire_.size()] = w;
      ++wire_count_;
      ++flood_in_flight_;
      ++stats_.flooded;
    }
    next_flood_ns_ += flood_.period_ns;
  }
}

void SimCanBus::deliver_due(std::int64_t now_ns) {
  while (wire_count_ > 0 && wire_[wire_head_].due_ns <= now_ns) {
    WireFrame& w = wire_[wire_head_];
    w.frame.stamp_ns = w.due_ns;
    for (int j = 0; j < endpoint_count_; ++j) {
      if (j == w.sender) continue;
      Endpoint& r = endpoints_[static_cast<std::size_t>(j)];
      if (r.bus_off_) continue;
      if (r.rx_count_ == r.rx_.size()) {
        ++r.counters_.rx_dropped;
        continue;
      }
      r.rx_[(r.rx_head_ + r.rx_count_) % r.rx_.size()] = w.frame;
      ++r.rx_count_;
      ++stats_.delivered;
    }
    if (w.injected) {
      --injected_in_flight_;
    } else if (w.sender >= 0) {
      --endpoints_[static_cast<std::size_t>(w.sender)].in_flight_;
    } else {
      --flood_in_flight_;
    }
    wire_head_ = (wire_head_ + 1) % wire_.size();
    --wire_count_;
  }
}

}  // namespace tandem::sim
