#pragma once
// tandem-drive-sim's command line (app/sim/main_tandem_drive_sim.cpp documents the options):
// the parsed arguments and the parsers of the option values. Each parser returns false (with
// `error` naming the option and what was expected, where it takes one) on a malformed value.
#include <cstdint>
#include <string>
#include <vector>

#include "hal/sim/joint_plant.hpp"

namespace tandem::drive_sim {

enum class FaultKind { emcy, kill, no_heartbeat, freeze_encoder };

struct Fault {
  FaultKind kind = FaultKind::emcy;
  int node = 0;
  std::uint16_t code = 0;
  double at_s = 0.0;
  bool done = false;
};

bool parse_int(const std::string& s, long lo, long hi, long& out);
bool parse_fault(const std::string& spec, Fault& f, std::string& error);

struct Args {
  std::string iface;
  std::vector<std::uint8_t> nodes;
  double duration_s = 0.0;           // 0 = until a signal
  std::int64_t step_ns = 1'000'000;  // dynamics and timers between frames
  std::vector<Fault> faults;
  int panel = 0;  // node id of the operator's panel; 0 = none
  std::string panel_file;
  struct JointBus {
    std::string iface;
    std::vector<std::uint8_t> ids;
  };
  std::vector<JointBus> joint_buses;
  sim::PushProfile push;
  int first_arm = 0;                       // --joint-arm: 0 left, 1 right
  std::int64_t plant_step_ns = 1'000'000;  // --plant-step-ms: the arms' gravity / push hold
  std::int64_t coalesce_ns = 0;            // --coalesce-us: wait after a wake-up for the burst
};

// "1,2,3" -> ids 1..127; false on anything else.
bool parse_ids(const std::string& v, std::vector<std::uint8_t>& out);
bool parse_double(const std::string& s, double& out);
bool parse_joint_bus(const std::string& v, Args::JointBus& b, std::string& error);
// FX,FY,FZ@START-STOP[:RAMP]
bool parse_push(const std::string& v, sim::PushProfile& p, std::string& error);

}  // namespace tandem::drive_sim
