#pragma once
// The arm buses as the config states them (arms.source: can): which interface carries which
// joints, the load each bus carries, and the checks that span the arms' keys (an arm bus is
// never the wheel bus: each bus has one SYNC producer; node ids are unique per bus and never
// the master's heartbeat id; every bus within the 70 % load limit).
#include <array>
#include <string>
#include <vector>

#include "app/config.hpp"
#include "hal/canopen/bus_load.hpp"

namespace tandem::app {

struct ArmBus {
  std::string interface;
  std::array<bool, 2> arm{};  // which arms' joints it carries (both: one shared bus, 14 joints)
  int drives = 0;
  canopen::BusLoad load;
};

// One entry per distinct interface of arms.left / arms.right, left first; empty unless
// arms.source is can.
std::vector<ArmBus> arm_buses(const Config& c);

// Appends "<file>: 'arms....': expected ..., got ..." for every problem.
void validate_arms(const Config& c, std::vector<std::string>& errors);

}  // namespace tandem::app
