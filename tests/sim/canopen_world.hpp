#pragma once
// The CANopen test world: a master and four emulated drives on one SimCanBus and SimClock.
#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <string>

#include "hal/canopen/master.hpp"
#include "hal/sim/sim_can_bus.hpp"
#include "hal/sim/sim_clock.hpp"
#include "hal/sim/sim_drive_node.hpp"

namespace tandem::sim::canopen_world {

using canopen::CanopenWheelBase;
using canopen::MasterConfig;
using hal::DriveRequest;
using hal::DriveState;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kTick = 5 * kMs;

struct World {
  SimClock clock{kMs};
  SimCanBus bus;
  SimCanBus::Endpoint* master_ep;
  SimCanBus::Endpoint* spare_ep;  // a third party on the bus, for injected frames
  std::array<std::unique_ptr<SimDriveNode>, hal::kWheels> nodes;
  std::unique_ptr<CanopenWheelBase> base;
  hal::WheelBaseState state;
  hal::Status last_read = hal::Status::failed;
  hal::Status last_write = hal::Status::failed;
  std::int64_t t = 0;

  explicit World(const MasterConfig& mc = {}, const canopen::DriveParams& dp = {},
                 const SimCanBusConfig& bc = {})
      : bus(clock, bc), master_ep(bus.add_endpoint()), spare_ep(bus.add_endpoint()) {
    for (int i = 0; i < hal::kWheels; ++i) {
      nodes[static_cast<std::size_t>(i)] = std::make_unique<SimDriveNode>(
          *bus.add_endpoint(), mc.node_ids[static_cast<std::size_t>(i)], dp);
      clock.add_listener(nodes[static_cast<std::size_t>(i)].get());
    }
    base = std::make_unique<CanopenWheelBase>(*master_ep, clock, mc);
  }
  canopen::DriveEmulator& drive(int i) { return nodes[static_cast<std::size_t>(i)]->drive(); }

  void start() {
    std::string err;
    ASSERT_TRUE(base->start(err)) << err;
    t = clock.now_ns();
  }
  // One controller tick: sleep to the next period, read, write.
  void tick(const hal::WheelCommand& cmd, bool write = true) {
    t += kTick;
    clock.sleep_until_ns(t);
    last_read = base->read(state);
    if (write) last_write = base->write(cmd);
  }
  void run(const hal::WheelCommand& cmd, int ticks, bool write = true) {
    for (int k = 0; k < ticks; ++k) tick(cmd, write);
  }
};

inline hal::WheelCommand command(DriveRequest r, std::array<double, 4> v = {0, 0, 0, 0}) {
  hal::WheelCommand c;
  c.request = r;
  c.velocity_radps = v;
  return c;
}

}  // namespace tandem::sim::canopen_world
