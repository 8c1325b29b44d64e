#include "hal/sim/sim_can_bus.hpp"

namespace tandem::sim {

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

SimCanBus::SimCanBus(const hal::Clock& clock, const SimCanBusConfig& config)
    : clock_(clock), config_(config), rng_(config.seed) {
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
  wire_.resize((endpoints_.size() + 1) * config_.tx_capacity);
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
  generate_flood(now);
  deliver_due(now);
}

hal::SendResult SimCanBus::transmit(int sender, const hal::CanFrame& frame, std::int64_t now_ns) {
  generate_flood(now_ns);
  deliver_due(now_ns);
  Endpoint& e = endpoints_[static_cast<std::size_t>(sender)];
  if (e.bus_off_) return hal::SendResult::bus_off;
  if (frame.len > 8) return hal::SendResult::failed;
  if (e.in_flight_ >= config_.tx_capacity) {
    ++e.counters_.tx_queue_full;
    return hal::SendResult::queue_full;
  }
  ++e.counters_.tx_frames;
  if (hit(drop_, drop_seen_, frame.id)) {
    ++stats_.dropped_by_fault;
    return hal::SendResult::sent;
  }
  WireFrame w{now_ns + config_.latency_ns, sender, frame};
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
  ++e.in_flight_;
  return hal::SendResult::sent;
}

void SimCanBus::generate_flood(std::int64_t now_ns) {
  if (flood_.period_ns <= 0 || flood_.id_count <= 0) return;
  while (next_flood_ns_ <= now_ns && next_flood_ns_ < flood_.stop_ns) {
    if (flood_in_flight_ < config_.tx_capacity) {
      WireFrame w{next_flood_ns_ + config_.latency_ns, -1, {}};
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
    if (w.sender >= 0) {
      --endpoints_[static_cast<std::size_t>(w.sender)].in_flight_;
    } else {
      --flood_in_flight_;
    }
    wire_head_ = (wire_head_ + 1) % wire_.size();
    --wire_count_;
  }
}

}  // namespace tandem::sim
