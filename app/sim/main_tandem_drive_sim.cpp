// tandem-drive-sim: CiA 402 drive emulators (hal/canopen/drive_emulator.hpp) on a SocketCAN
// interface, one process for the listed nodes. Used by the hardware-in-loop harness on vcan and
// for bench tests against the real controller.
//
//   tandem-drive-sim [--can IFACE --nodes 1,2,3,4] [--joint-bus IFACE:ID,...]... [--push SPEC]
//                    [--duration S] [--step-ms 1] [--fault SPEC]...
//   --step-ms: how often the drives advance between frames (heartbeat timing resolution)
//   SPEC: emcy:NODE:CODE@SECONDS   fault with that EMCY code (hex 0x2310 or decimal)
//         kill:NODE@SECONDS        the node stops answering (no frames in or out)
//         noheartbeat:NODE@SECONDS the node stops its heartbeat producer
//         freeze:NODE@SECONDS      the node's encoder stops (position held, velocity 0; alive)
//         (a wheel or a joint node; with the same id on two interfaces, both). SECONDS count
//         from `drive-sim ready` for a wheel node, and for a joint node from when all of this
//         process's joint drives were first operation enabled, as --push does: the arms'
//         start-up (18 drives configured by SDO) took up to 8 s under TCG, and a joint fault
//         at 6 s then hit a start-up, not a running robot.
//   --joint-bus IFACE:ID,ID,...: arm joint drives (DriveKind::joint, CST / CSP) on IFACE, s0..w2
//         in that order; 7 ids = one arm (the first --joint-bus is the left arm, a second the
//         right), 14 ids = both arms on one interface (left's 7, then right's). Each arm is
//         coupled to its physics by hal/sim/joint_plant.hpp: gravity (the firmware's gravity
//         compensation is what holds it up) and the push below; it starts at
//         sim::nominal_arm_configuration. One socket per interface, beside the wheels' (a joint
//         id must not be a wheel or panel id on the same interface).
//   --joint-arm left|right: the arm of the first --joint-bus (default left); right takes one
//         --joint-bus of 7 ids: one process per arm bus (the HIL's arms_can), each arm with its
//         own gravity, Jacobian and start pose.
//   --fifo PRIO: run at SCHED_FIFO PRIO (above a SCHED_FIFO controller on the same CPU).
//   --coalesce-us US: after poll() wakes on a frame, wait US (0..2000, default 0) before draining
//         the buses, so a master's burst (SYNC and RPDOs) is one pass, not a wake-up per frame
//         (under TCG each wake-up is costly; the HIL's robot scenarios use 500).
//   --plant-step-ms N: how often the arms' gravity and push are recomputed (a zero-order hold,
//         default 1 ms; the HIL under TCG uses the SYNC period, 5 ms: the model is most of a
//         joint process's own CPU time there).
//   --push FX,FY,FZ@START-STOP[:RAMP]: a force in N (URDF base frame, x forward) on each
//         gripper from START to STOP seconds after all of this process's joint drives were
//         first operation enabled (not after `drive-sim ready`: under TCG the master's start-up
//         took up to 8 s, and a 3-9 s push was then over before the arms were controlled),
//         ramped over RAMP s (default 0), as J^T F on the joints (the socketcan backend's
//         hil_push for these arms).
//   --panel ID --panel-file FILE: also the operator's panel (hal/canopen/input_node.hpp) as node
//         ID; its input byte (e-stop released 0x01, enable 0x02, arm 0x04, reset 0x08, disarm
//         0x10) is read from FILE (a number, e.g. 3) every 20 ms, so a script presses buttons
//         by writing the file. --nodes may be empty (a panel alone, in its own process).
//
//   --world TASK [--world-seed N] [--world-dyad D] [--world-lead-in S] [--world-settle S2]: the
//   table and the
//         simulated human leader on this side (app/sim/drive_sim_world.hpp): the human leads
//         the dyad-motion task TASK (seed N, dyad style D) once every drive is enabled and S
//         seconds (default 3) have passed. Needs both arms (14 joint ids) and the four wheels
//         (--nodes in FL, FR, RL, RR order) in this process. Prints `world start ...`, `world
//         done ...` S2 seconds (default 1) after the plan's end, and `world-summary ...` at exit
//         (goal error, rms base velocity error, interaction force: ground truth).
//
// What a drive does when the master's heartbeat stops is what the master configured by SDO
// (0x1016:01 consumer, 0x6007 abort connection, 0x1029:01 error behaviour; the profiles' defaults
// until then), as on a real drive: nothing here decides it.
//
// Output (stdout, one line each, for scripts): `drive-sim ready`, every drive state or NMT
// change `drive t=S node=N nmt=... state=... velocity_radps=V`, every change of those three
// objects `drive-config t=S node=N consumer=0x... abort_connection=... comm_error=...`, and at
// exit one `drive-summary node=N ...` per node. Joint nodes: `joint t=S node=N nmt=... state=...
// position_rad=Q arm=left|right iface=IF emcy=0x...` on every state or NMT change (Q the URDF
// angle), `drive-config` as above, and `drive-summary node=N kind=joint ...` at exit, then one
// `drive-bus-summary iface=IF ...` per joint interface. Exits on SIGINT/SIGTERM or after
// --duration.
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "app/posix_clock.hpp"
#include "app/sim/drive_sim_args.hpp"
#include "app/sim/drive_sim_lag.hpp"
#include "app/sim/drive_sim_world.hpp"
#include "hal/canopen/drive_emulator.hpp"
#include "hal/canopen/input_node.hpp"
#include "hal/canopen/rx_ids.hpp"
#include "hal/sim/joint_plant.hpp"
#include "hal/socketcan/socketcan_bus.hpp"

namespace {

using namespace tandem;
using namespace tandem::drive_sim;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// The drives' receive filter on one interface: their RPDO1 / SDO, NMT, SYNC and every node's
// heartbeat (which one a drive consumes is its 0x1016:01, the master's to set).
std::vector<std::uint32_t> drive_filter(const std::vector<std::uint8_t>& nodes) {
  std::vector<std::uint32_t> ids = canopen::drive_rx_ids(nodes, 1);
  for (std::uint32_t n = 2; n <= canopen::kMaxNodeId; ++n)
    ids.push_back(canopen::kCobHeartbeat + n);
  return ids;
}

// The panel's input byte from the file a script writes; the last value when it cannot be read.
std::uint8_t read_panel(const std::string& path, std::uint8_t last) {
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (f == nullptr) return last;
  long v = 0;
  const bool ok = std::fscanf(f, "%li", &v) == 1 && v >= 0 && v <= 255;
  std::fclose(f);
  return ok ? static_cast<std::uint8_t>(v) : last;
}

int usage(const std::string& msg) {
  std::fprintf(
      stderr,
      "tandem-drive-sim: %s\nusage: tandem-drive-sim [--can IFACE --nodes 1,2,3,4] "
      "[--joint-bus IFACE:ID,...(7 or 14 ids)]... [--joint-arm left|right] "
      "[--plant-step-ms MS] [--coalesce-us US] [--fifo PRIO] [--push FX,FY,FZ@START-STOP[:RAMP]] "
      "[--duration S] [--step-ms MS] [--fault "
      "emcy:N:CODE@S|kill:N@S|noheartbeat:N@S|freeze:N@S]... "
      "[--panel ID --panel-file FILE] [--world TASK [--world-seed N] "
      "[--world-dyad D] [--world-lead-in S] [--world-settle S]]\n",
      msg.c_str());
  return 2;
}

struct Seen {
  canopen::NmtState nmt = canopen::NmtState::boot_up;
  canopen::DriveState state = canopen::DriveState::not_ready_to_switch_on;
  bool first = true;
  std::uint32_t consumer = 0;
  canopen::AbortConnection abort_connection = canopen::kAbortConnectionDefault;
  canopen::CommErrorBehaviour comm_error = canopen::kCommErrorDefault;
};

// The reaction objects as the master left them: the values as on the bus, then their meaning.
void print_config(double t_s, const canopen::DriveEmulator& d) {
  std::printf(
      "drive-config t=%.3f node=%u consumer=0x%08X abort_connection=%d comm_error=%u "
      "(%s, %s)\n",
      t_s, d.node_id(), static_cast<unsigned>(d.consumer_heartbeat()),
      static_cast<int>(d.abort_connection()), static_cast<unsigned>(d.comm_error_behaviour()),
      canopen::to_string(d.abort_connection()), canopen::to_string(d.comm_error_behaviour()));
}

// Reports a state / NMT change (true) and prints a change of the reaction objects.
bool changed(double t_s, const canopen::DriveEmulator& d, Seen& s) {
  if (s.consumer != d.consumer_heartbeat() || s.abort_connection != d.abort_connection() ||
      s.comm_error != d.comm_error_behaviour()) {
    s.consumer = d.consumer_heartbeat();
    s.abort_connection = d.abort_connection();
    s.comm_error = d.comm_error_behaviour();
    print_config(t_s, d);
    std::fflush(stdout);
  }
  if (!s.first && s.nmt == d.nmt_state() && s.state == d.state()) return false;
  s.first = false;
  s.nmt = d.nmt_state();
  s.state = d.state();
  return true;
}

void inject(const Fault& f, canopen::DriveEmulator& d, double t_s) {
  if (f.kind == FaultKind::emcy) d.inject_fault(f.code);
  if (f.kind == FaultKind::kill) d.kill();
  if (f.kind == FaultKind::no_heartbeat) d.set_heartbeat_enabled(false);
  if (f.kind == FaultKind::freeze_encoder) d.set_encoder_frozen(true);
  std::printf("drive-fault t=%.3f node=%d\n", t_s, f.node);
}

// The joint buses as JointDriveSim will take them (one or two arms, distinct ids per interface),
// and no joint id that is a wheel or panel id on the same interface (both would answer its SDO
// and PDO ids): before any socket is opened.
bool check_joint_ids(const Args& a, std::string& error) {
  std::vector<sim::JointBusSpec> specs;
  for (const Args::JointBus& b : a.joint_buses) specs.push_back({nullptr, b.iface, b.ids});
  sim::JointDriveSimConfig c = sim::default_joint_drive_sim_config();
  c.push = a.push;
  c.first_arm = a.first_arm;
  c.plant_step_ns = a.plant_step_ns;
  if (!specs.empty() && !sim::JointDriveSim::validate(specs, c, error)) return false;
  for (const Args::JointBus& b : a.joint_buses) {
    if (b.iface != a.iface) continue;
    for (std::uint8_t id : b.ids) {
      bool clash = id == a.panel;
      for (std::uint8_t n : a.nodes) clash = clash || n == id;
      if (clash) {
        error = "--joint-bus " + b.iface + ": node id " + std::to_string(id) +
                " is also a --nodes/--panel id on --can " + a.iface + "; expected distinct ids";
        return false;
      }
    }
  }
  return true;
}

// One socket per joint interface (two --joint-bus on one interface share it), then the joint
// drives and their plants on them (hal/sim/joint_plant.hpp), starting at the nominal pose.
std::unique_ptr<sim::JointDriveSim> open_joints(
    const Args& a, std::vector<std::unique_ptr<socketcan::SocketCanBus>>& buses,
    std::string& error) {
  std::vector<std::string> names;
  std::vector<std::vector<std::uint8_t>> ids;
  for (const Args::JointBus& b : a.joint_buses) {
    std::size_t k = 0;
    while (k < names.size() && names[k] != b.iface) ++k;
    if (k == names.size()) {
      names.push_back(b.iface);
      ids.emplace_back();
    }
    ids[k].insert(ids[k].end(), b.ids.begin(), b.ids.end());
  }
  for (std::size_t k = 0; k < names.size(); ++k) {
    socketcan::SocketCanOptions o;
    o.interface = names[k];
    o.rx_ids = drive_filter(ids[k]);
    auto bus = socketcan::SocketCanBus::open(o, error);
    if (!bus) return nullptr;
    buses.push_back(std::move(bus));
  }
  std::vector<sim::JointBusSpec> specs;
  for (const Args::JointBus& b : a.joint_buses) {
    std::size_t k = 0;
    while (names[k] != b.iface) ++k;
    specs.push_back({buses[k].get(), b.iface, b.ids});
  }
  sim::JointDriveSimConfig c = sim::default_joint_drive_sim_config();
  c.push = a.push;
  c.first_arm = a.first_arm;
  c.plant_step_ns = a.plant_step_ns;
  return sim::JointDriveSim::create(specs, c, error);
}

template <typename Rel>
void print_bus_events(socketcan::SocketCanBus& bus, const Rel& rel) {
  bus.poll_link();
  socketcan::BusEvent e;
  while (bus.next_event(e)) {
    std::printf("drive-bus t=%.3f event=%s from=%s to=%s iface=%s\n", rel(e.time_ns),
                socketcan::to_string(e.kind), hal::to_string(e.from), hal::to_string(e.to),
                bus.interface().c_str());
  }
}

void print_joint_summaries(const sim::JointDriveSim& joints,
                           const std::vector<std::unique_ptr<socketcan::SocketCanBus>>& buses) {
  for (int k = 0; k < joints.drive_count(); ++k) {
    const canopen::DriveEmulator& d = joints.drive(k);
    const auto& c = d.counters();
    std::printf(
        "drive-summary node=%u kind=joint arm=%s iface=%s nmt=%s state=%s position_rad=%.4f "
        "torque_per_mille=%d emcy=0x%04X syncs=%" PRIu64 " rpdos=%" PRIu64 " sdo=%" PRIu64
        " hb_timeouts=%" PRIu64 " send_failures=%" PRIu64 " malformed=%" PRIu64
        " consumer=0x%08X abort_connection=%d comm_error=%u\n",
        d.node_id(), joints.arm_of(k) == 0 ? "left" : "right", joints.bus_name(k).c_str(),
        canopen::to_string(d.nmt_state()), canopen::to_string(d.state()),
        joints.drive_position_rad(k), static_cast<int>(d.torque_actual_per_mille()),
        d.last_emcy_code(), c.syncs, c.rpdos, c.sdo_requests, c.heartbeat_timeouts, c.send_failures,
        c.malformed, static_cast<unsigned>(d.consumer_heartbeat()),
        static_cast<int>(d.abort_connection()), static_cast<unsigned>(d.comm_error_behaviour()));
  }
  for (const auto& b : buses) {
    const hal::BusCounters bc = b->counters();
    std::printf("drive-bus-summary iface=%s tx=%" PRIu64 " rx=%" PRIu64 " tx_dropped=%" PRIu64
                " rx_dropped=%" PRIu64 " error_frames=%" PRIu64 "\n",
                b->interface().c_str(), bc.tx_frames, bc.rx_frames, bc.tx_dropped, bc.rx_dropped,
                bc.error_frames);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  int fifo_priority = 0;  // --fifo: 0 = the default scheduler
  WorldArgs world_args;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) return usage(k + ": expected a value");
    const std::string v = argv[++i];
    if (k == "--can") {
      a.iface = v;
    } else if (k == "--nodes") {
      if (!parse_ids(v, a.nodes)) return usage("--nodes " + v + ": expected ids 1..127");
    } else if (k == "--joint-bus") {
      Args::JointBus b;
      std::string error;
      if (!parse_joint_bus(v, b, error)) return usage(error);
      a.joint_buses.push_back(b);
    } else if (k == "--joint-arm") {
      if (v != "left" && v != "right")
        return usage("--joint-arm " + v + ": expected left or right");
      a.first_arm = v == "right" ? 1 : 0;
    } else if (k == "--plant-step-ms") {
      long ms = 0;
      if (!parse_int(v, 1, 20, ms)) return usage("--plant-step-ms " + v + ": expected 1..20");
      a.plant_step_ns = ms * 1'000'000;
    } else if (k == "--coalesce-us") {
      long us = 0;
      if (!parse_int(v, 0, 2000, us)) return usage("--coalesce-us " + v + ": expected 0..2000");
      a.coalesce_ns = us * 1'000;
    } else if (k == "--fifo") {
      long prio = 0;
      if (!parse_int(v, 1, 99, prio))
        return usage("--fifo " + v + ": expected a SCHED_FIFO priority 1..99");
      fifo_priority = static_cast<int>(prio);
    } else if (k == "--push") {
      std::string error;
      if (!parse_push(v, a.push, error)) return usage(error);
    } else if (k == "--duration") {
      char* end = nullptr;
      a.duration_s = std::strtod(v.c_str(), &end);
      if (*end != '\0' || !(a.duration_s >= 0.0)) return usage("--duration " + v + ": expected seconds >= 0");
    } else if (k == "--step-ms") {
      long ms = 0;
      if (!parse_int(v, 1, 100, ms)) return usage("--step-ms " + v + ": expected 1..100");
      a.step_ns = ms * 1'000'000;
    } else if (k == "--panel") {
      long id = 0;
      if (!parse_int(v, 1, 127, id)) return usage("--panel " + v + ": expected a node id 1..127");
      a.panel = static_cast<int>(id);
    } else if (k == "--panel-file") {
      a.panel_file = v;
    } else if (k == "--world") {
      world_args.task = v;
    } else if (k == "--world-seed") {
      long seed = 0;
      if (!parse_int(v, 0, 2147483647L, seed))
        return usage("--world-seed " + v + ": expected 0..2^31-1");
      world_args.seed = static_cast<std::uint64_t>(seed);
    } else if (k == "--world-dyad") {
      long d = 0;
      if (!parse_int(v, 0, 1000, d)) return usage("--world-dyad " + v + ": expected 0..1000");
      world_args.dyad = static_cast<int>(d);
    } else if (k == "--world-settle") {
      if (!parse_double(v, world_args.settle_after_s) || !(world_args.settle_after_s >= 0.0))
        return usage("--world-settle " + v + ": expected seconds >= 0");
    } else if (k == "--world-lead-in") {
      if (!parse_double(v, world_args.lead_in_s))
        return usage("--world-lead-in " + v + ": expected seconds");
    } else if (k == "--fault") {
      Fault f;
      std::string error;
      if (!parse_fault(v, f, error)) return usage(error);
      a.faults.push_back(f);
    } else {
      return usage("unknown option " + k);
    }
  }
  if (a.push.enabled() && a.joint_buses.empty()) return usage("--push needs --joint-bus");
  const bool wheels = !a.nodes.empty() || a.panel != 0;
  if (wheels && a.iface.empty()) return usage("--nodes and --panel need --can IFACE");
  if (!a.iface.empty() && !wheels) return usage("--can IFACE needs --nodes or --panel");
  if (!wheels && a.joint_buses.empty())
    return usage("--can with --nodes (or --panel), or --joint-bus, is required");
  if ((a.panel != 0) != !a.panel_file.empty()) return usage("--panel and --panel-file go together");
  std::string error;
  if (!check_joint_ids(a, error)) return usage(error);
  if (!world_args.task.empty()) {
    const std::string e = validate(world_args);
    if (!e.empty()) return usage(e);
    std::size_t joint_ids = 0;
    for (const Args::JointBus& b : a.joint_buses) joint_ids += b.ids.size();
    if (a.nodes.size() != model::kMecanumWheels || joint_ids != 14 || a.first_arm != 0)
      return usage(
          "--world needs the four wheels (--nodes FL,FR,RL,RR) and both arms (14 joint "
          "ids) in this process");
  }
  // The drives of a bench share a CPU with the controller, whose loop runs at SCHED_FIFO: above
  // it they answer in time (they sleep in poll() between frames), below it they fall behind.
  if (fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = fifo_priority;
    if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
      std::fprintf(stderr, "tandem-drive-sim: --fifo %d: sched_setscheduler: %s\n", fifo_priority,
                   std::strerror(errno));
      return 2;
    }
  }

  std::unique_ptr<socketcan::SocketCanBus> bus;
  if (wheels) {
    socketcan::SocketCanOptions o;
    o.interface = a.iface;
    o.rx_ids = drive_filter(a.nodes);
    bus = socketcan::SocketCanBus::open(o, error);
    if (!bus) {
      std::fprintf(stderr, "tandem-drive-sim: %s\n", error.c_str());
      return 1;
    }
  }
  std::vector<std::unique_ptr<socketcan::SocketCanBus>> joint_bus;
  std::unique_ptr<sim::JointDriveSim> joints;
  if (!a.joint_buses.empty()) {
    joints = open_joints(a, joint_bus, error);
    if (!joints) {
      std::fprintf(stderr, "tandem-drive-sim: %s\n", error.c_str());
      return 1;
    }
  }
  std::vector<std::unique_ptr<canopen::DriveEmulator>> drives;
  for (std::uint8_t n : a.nodes) drives.push_back(std::make_unique<canopen::DriveEmulator>(n, *bus));
  std::vector<Seen> seen(drives.size());
  std::vector<Seen> joint_seen(joints ? static_cast<std::size_t>(joints->drive_count()) : 0);
  std::unique_ptr<DriveSideWorld> world;
  if (!world_args.task.empty()) {
    world = std::make_unique<DriveSideWorld>(
        world_args, *joints,
        std::array<const canopen::DriveEmulator*, model::kMecanumWheels>{
            drives[0].get(), drives[1].get(), drives[2].get(), drives[3].get()});
  }
  bool world_done_printed = false;
  std::unique_ptr<canopen::InputNodeEmulator> panel;
  if (a.panel != 0)
    panel = std::make_unique<canopen::InputNodeEmulator>(static_cast<std::uint8_t>(a.panel), *bus);
  std::int64_t next_panel_read = 0;
  std::int64_t next_link_poll = 0;
  std::vector<pollfd> fds;
  if (bus) fds.push_back({bus->fd(), POLLIN, 0});
  for (const auto& jb : joint_bus) fds.push_back({jb->fd(), POLLIN, 0});

  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  app::PosixClock clock;
  const std::int64_t t0 = clock.now_ns();
  const std::int64_t step_ns = a.step_ns;
  std::int64_t last_ns = t0;
  static LagStats lag;  // 16 KiB: not on the stack
  // One pass's frames from every bus (reserved once; a longer backlog takes more passes).
  struct Rx {
    hal::CanFrame frame;
    int bus = -1;  // -1: the wheel bus (--can), else joint_bus[bus]
  };
  constexpr std::size_t kRxBatch = 4096;
  std::vector<Rx> rx;
  rx.reserve(kRxBatch);
  std::printf("drive-sim ready iface=%s nodes=%zu joints=%d\n", a.iface.c_str(), drives.size(),
              joints ? joints->drive_count() : 0);
  std::fflush(stdout);
  auto rel = [&](std::int64_t t) { return static_cast<double>(t - t0) * 1e-9; };
  // The time a fault's @SECONDS is compared with (see the usage above); -1: not started yet.
  auto fault_time_s = [&](const Fault& f, std::int64_t t) {
    for (int k = 0; joints && k < joints->drive_count(); ++k) {
      if (joints->drive(k).node_id() != f.node) continue;
      const std::int64_t origin = joints->enabled_at_ns();
      return origin < 0 ? -1.0 : static_cast<double>(t - t0 - origin) * 1e-9;
    }
    return rel(t);
  };
  auto report = [&](std::int64_t now) {
    for (std::size_t i = 0; i < drives.size(); ++i) {
      const auto& d = *drives[i];
      if (!changed(rel(now), d, seen[i])) continue;
      std::printf("drive t=%.3f node=%u nmt=%s state=%s velocity_radps=%.3f emcy=0x%04X\n",
                  rel(now), d.node_id(), canopen::to_string(d.nmt_state()),
                  canopen::to_string(d.state()), d.actual_velocity_radps(), d.last_emcy_code());
      std::fflush(stdout);
    }
    for (std::size_t i = 0; i < joint_seen.size(); ++i) {
      const int k = static_cast<int>(i);
      const auto& d = joints->drive(k);
      if (!changed(rel(now), d, joint_seen[i])) continue;
      std::printf(
          "joint t=%.3f node=%u nmt=%s state=%s position_rad=%.4f arm=%s iface=%s emcy=0x%04X\n",
          rel(now), d.node_id(), canopen::to_string(d.nmt_state()), canopen::to_string(d.state()),
          joints->drive_position_rad(k), joints->arm_of(k) == 0 ? "left" : "right",
          joints->bus_name(k).c_str(), d.last_emcy_code());
      std::fflush(stdout);
    }
  };

  while (g_stop == 0) {
    const std::int64_t now = clock.now_ns();
    if (a.duration_s > 0.0 && rel(now) >= a.duration_s) break;
    for (Fault& f : a.faults) {
      if (f.done || fault_time_s(f, now) < f.at_s) continue;
      f.done = true;
      for (auto& d : drives) {
        if (d->node_id() == f.node) inject(f, *d, rel(now));
      }
      for (int k = 0; joints && k < joints->drive_count(); ++k) {
        if (joints->drive(k).node_id() == f.node) inject(f, joints->drive(k), rel(now));
      }
    }
    const std::int64_t wait_ns = last_ns + step_ns - now;
    const int ready = ::poll(fds.data(), fds.size(),
                             wait_ns > 0 ? static_cast<int>((wait_ns + 999'999) / 1'000'000) : 0);
    // Every bus drained first, then the frames handled in the order of their kernel stamps:
    // each frame at its own time, across buses. Handled bus by bus, a burst on the wheel bus
    // (later stamps) pushed the time past the joint buses' frames, so a backlog of several
    // SYNCs on a joint bus ran at one instant: their TPDOs reported no motion and no torque
    // between them (a drive enabled in CST answered 0 N m with the arm's weight on it).
    if (ready > 0 && a.coalesce_ns > 0) clock.sleep_until_ns(clock.now_ns() + a.coalesce_ns);
    rx.clear();
    hal::CanFrame f;
    while (rx.size() < kRxBatch && bus && bus->receive(f)) rx.push_back({f, -1});
    for (std::size_t k = 0; k < joint_bus.size(); ++k) {
      while (rx.size() < kRxBatch && joint_bus[k]->receive(f)) {
        rx.push_back({f, static_cast<int>(k)});
      }
    }
    std::stable_sort(rx.begin(), rx.end(),
                     [](const Rx& x, const Rx& y) { return x.frame.stamp_ns < y.frame.stamp_ns; });
    for (const Rx& r : rx) {
      lag.add(clock.now_ns() - r.frame.stamp_ns);
      const std::int64_t t = r.frame.stamp_ns > last_ns ? r.frame.stamp_ns : last_ns;
      if (r.bus < 0) {
        for (auto& d : drives) {
          d->advance_to(t - t0);
          d->on_frame(r.frame, t - t0);
        }
        if (panel) panel->on_frame(r.frame, t - t0);
      } else {
        // the plants step up to t first
        joints->on_frame(*joint_bus[static_cast<std::size_t>(r.bus)], r.frame, t - t0);
      }
      last_ns = t;
      // After every frame: a slow host (TCG) drains bursts of frames in one pass, and a state
      // held for less than the burst would otherwise never be printed.
      report(last_ns);
    }
    // The drives' time runs on the frames' stamps while frames wait: moved on to the wall clock
    // here only when none did (poll timed out), for heartbeats and timers on a quiet bus. Moved
    // on after every pass, a process running behind (TCG) handled its whole next backlog at
    // that later instant: several SYNCs at one time, TPDOs with no motion or torque between.
    const std::int64_t t = clock.now_ns();
    if (ready == 0 && t > last_ns) last_ns = t;
    for (auto& d : drives) d->advance_to(last_ns - t0);
    if (joints) joints->advance_to(last_ns - t0);
    if (world && !world->started()) {
      if (world->start_when_enabled(last_ns - t0, error)) world->print_start(stdout, rel(last_ns));
      if (!error.empty()) {
        std::fprintf(stderr, "tandem-drive-sim: --world: %s\n", error.c_str());
        return 1;
      }
    }
    if (world && !world_done_printed && world->done()) {
      world_done_printed = true;
      world->print_summary(stdout, "world done", rel(last_ns));
    }
    if (panel) {
      if (last_ns >= next_panel_read) {
        next_panel_read = last_ns + 20'000'000;
        const std::uint8_t before = panel->inputs();
        panel->set_inputs(read_panel(a.panel_file, before), last_ns - t0);
        if (panel->inputs() != before) {
          std::printf("panel t=%.3f node=%d inputs=0x%02X\n", rel(last_ns), a.panel,
                      panel->inputs());
          std::fflush(stdout);
        }
      }
      panel->advance_to(last_ns - t0);
    }
    // The links (an ioctl each) ten times a second, not on every wake-up.
    if (last_ns >= next_link_poll) {
      next_link_poll = last_ns + 100'000'000;
      if (bus) print_bus_events(*bus, rel);
      for (auto& jb : joint_bus) print_bus_events(*jb, rel);
    }
    report(last_ns);
  }
  if (bus) {
    for (const auto& d : drives) {
      const auto& c = d->counters();
      std::printf(
          "drive-summary node=%u nmt=%s state=%s velocity_radps=%.4f emcy=0x%04X syncs=%" PRIu64
          " rpdos=%" PRIu64 " sdo=%" PRIu64 " hb_timeouts=%" PRIu64 " send_failures=%" PRIu64
          " malformed=%" PRIu64 " consumer=0x%08X abort_connection=%d comm_error=%u\n",
          d->node_id(), canopen::to_string(d->nmt_state()), canopen::to_string(d->state()),
          d->actual_velocity_radps(), d->last_emcy_code(), c.syncs, c.rpdos, c.sdo_requests,
          c.heartbeat_timeouts, c.send_failures, c.malformed,
          static_cast<unsigned>(d->consumer_heartbeat()), static_cast<int>(d->abort_connection()),
          static_cast<unsigned>(d->comm_error_behaviour()));
    }
    const hal::BusCounters bc = bus->counters();
    std::printf("drive-bus-summary tx=%" PRIu64 " rx=%" PRIu64 " tx_dropped=%" PRIu64
                " rx_dropped=%" PRIu64 " error_frames=%" PRIu64 "\n",
                bc.tx_frames, bc.rx_frames, bc.tx_dropped, bc.rx_dropped, bc.error_frames);
  }
  if (joints) print_joint_summaries(*joints, joint_bus);
  if (world) world->print_summary(stdout, "world-summary", rel(clock.now_ns()));
  lag.print(rel(clock.now_ns()));
  return 0;
}
