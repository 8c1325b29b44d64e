// tandem-hil-master: the CANopen wheel master (hal/canopen/master.hpp) on a SocketCAN bus at
// the firmware's 5 ms period, with a minimal safety reaction, for the hardware-in-loop harness.
// It exercises the same CanopenWheelBase + SocketCanBus pair the firmware's socketcan backend
// uses; arms, estimator and the full safety monitor are not involved (see docs / the report).
//
//   tandem-hil-master --can IFACE [--nodes 1,2,3,4] [--duration S] [--amplitude RADPS]
//                     [--heartbeat-timeout-ms 35] [--consumer-ms 100] [--stale-ticks 3]
//
// Commands v(t) = A sin(2 pi t / 4 s) (wheels 2 and 4 mirrored). Latches a safe stop (quick
// stop, then zero targets) on: a drive heartbeat lost, an EMCY, a drive in fault, TPDO stale for
// --stale-ticks ticks, bus error-passive / bus-off / down, or RPDO/SYNC sends failing 3 ticks in a row.
// Prints `master ...` lines; the last is `master-summary ... result=ok|safe_stop`.
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "app/posix_clock.hpp"
#include "hal/canopen/master.hpp"
#include "hal/socketcan/canopen_ids.hpp"
#include "hal/socketcan/error_frame.hpp"
#include "hal/socketcan/socketcan_bus.hpp"

using namespace tandem;

int main(int argc, char** argv) {
  std::string iface = "vcan0";
  std::vector<std::uint8_t> nodes{1, 2, 3, 4};
  double duration_s = 10.0, amplitude = 3.0;
  // Defaults are the firmware's; the harness widens them because TCG stalls the guest for tens
  // of milliseconds at a time (timing inside QEMU is not representative, see docs/timing.md).
  long hb_timeout_ms = 35, consumer_ms = 100, stale_ticks = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--can") iface = v;
    else if (k == "--duration") duration_s = std::atof(v.c_str());
    else if (k == "--amplitude") amplitude = std::atof(v.c_str());
    else if (k == "--heartbeat-timeout-ms") hb_timeout_ms = std::atol(v.c_str());
    else if (k == "--consumer-ms") consumer_ms = std::atol(v.c_str());
    else if (k == "--stale-ticks") stale_ticks = std::atol(v.c_str());
    else if (k == "--nodes") {
      nodes.clear();
      for (std::size_t p = 0; p < v.size();) {
        nodes.push_back(static_cast<std::uint8_t>(std::atoi(v.c_str() + p)));
        const auto c = v.find(',', p);
        p = c == std::string::npos ? v.size() : c + 1;
      }
    } else {
      std::fprintf(stderr, "tandem-hil-master: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (nodes.size() != hal::kWheels) {
    std::fprintf(stderr, "tandem-hil-master: --nodes: expected 4 node ids\n");
    return 2;
  }
  socketcan::SocketCanOptions o;
  o.interface = iface;
  o.rx_ids = socketcan::master_rx_ids(nodes);
  std::string error;
  auto bus = socketcan::SocketCanBus::open(o, error);
  if (!bus) {
    std::fprintf(stderr, "tandem-hil-master: %s\n", error.c_str());
    return 1;
  }
  app::PosixClock clock;
  canopen::MasterConfig mc;
  for (std::size_t i = 0; i < nodes.size(); ++i) mc.node_ids[i] = nodes[i];
  if (hb_timeout_ms <= 0 || consumer_ms <= 0 || consumer_ms > 60000 || stale_ticks <= 0) {
    std::fprintf(stderr, "tandem-hil-master: timeouts must be > 0 (consumer <= 60000 ms)\n");
    return 2;
  }
  mc.drive_consumer_timeout_ms = static_cast<std::uint16_t>(consumer_ms);
  mc.drive_heartbeat_timeout_ns = hb_timeout_ms * 1'000'000;
  mc.boot_timeout_ns = 5'000'000'000;  // TCG boots the drive processes slowly
  mc.sdo_timeout_ns = 200'000'000;
  canopen::CanopenWheelBase master(*bus, clock, mc);
  if (!master.start(error)) {
    std::printf("master start failed: %s\n", error.c_str());
    return 1;
  }
  std::printf("master started\n");
  std::fflush(stdout);

  const std::int64_t period = mc.sync_period_ns;
  const std::int64_t t0 = clock.now_ns();
  bool stopped = false;
  std::string reason;
  int stale_run = 0, txfail_run = 0;
  std::uint64_t last_tx_failed = 0, follow_samples = 0, follow_bad = 0, late_ticks = 0;
  std::int64_t max_late_ns = 0;
  double max_follow_err = 0.0;
  int enabled_all_tick = -1;
  hal::WheelCommand cmd;
  hal::WheelCommand prev;
  char buf[96];
  // A late tick is not caught up with a burst of SYNCs: the schedule moves on (like a drive
  // would see from a real controller that overran) and the overrun is counted.
  std::int64_t deadline = t0;
  const std::int64_t end_ns = t0 + static_cast<std::int64_t>(duration_s * 1e9);
  std::int64_t k = 0;
  for (; deadline < end_ns; ++k, deadline += period) {
    clock.sleep_until_ns(deadline);
    const std::int64_t now = clock.now_ns();
    const std::int64_t late = now - deadline;
    if (late > max_late_ns) max_late_ns = late;
    if (late > period) {
      ++late_ticks;
      deadline += (late / period) * period;
    }
    const double t = static_cast<double>(now - t0) * 1e-9;
    hal::WheelBaseState st;
    const hal::Status rs = master.read(st);
    bus->poll_link();
    socketcan::BusEvent ev;
    while (bus->next_event(ev)) {
      std::printf("master bus-event t=%.3f kind=%s from=%s to=%s classes=%s\n", t,
                  socketcan::to_string(ev.kind), hal::to_string(ev.from), hal::to_string(ev.to),
                  socketcan::describe_error_classes(ev.error_class, buf, sizeof(buf)));
    }
    std::string why;
    const hal::BusState bs = bus->state();
    if (bs == hal::BusState::error_passive || bs == hal::BusState::bus_off ||
        bs == hal::BusState::down) {
      why = std::string("bus_") + hal::to_string(bs);
    }
    bool all_enabled = true;
    for (int w = 0; w < hal::kWheels && why.empty(); ++w) {
      const hal::DriveStatus& d = st.drive[static_cast<std::size_t>(w)];
      all_enabled = all_enabled && d.state == hal::DriveState::operation_enabled;
      std::snprintf(buf, sizeof(buf), "node=%u", nodes[static_cast<std::size_t>(w)]);
      if (!d.heartbeat_ok) {
        why = std::string("drive_heartbeat_lost ") + buf + " since_last_tpdo_ms=" +
              std::to_string((now - d.last_tpdo_ns) / 1'000'000);
      } else if (d.emcy_pending) {
        std::snprintf(buf, sizeof(buf), "node=%u code=0x%04X class=%s",
                      nodes[static_cast<std::size_t>(w)], d.emcy_code,
                      canopen::emcy_code_class(d.emcy_code));
        why = std::string("drive_emcy ") + buf;
      } else if (d.state == hal::DriveState::fault || d.state == hal::DriveState::fault_reaction_active) {
        std::snprintf(buf, sizeof(buf), "node=%u statusword=0x%04X",
                      nodes[static_cast<std::size_t>(w)], d.statusword);
        why = std::string("drive_fault ") + buf;
      }
    }
    // Until every drive has reported operation enabled once (or a grace of 1 s) a missing or
    // old TPDO is the drives still coming up, not a fault.
    const bool armed = enabled_all_tick >= 0 || k > 200;
    stale_run = rs == hal::Status::stale ? stale_run + 1 : 0;
    if (why.empty() && armed && stale_run >= stale_ticks) {
      std::size_t oldest = 0;
      for (std::size_t w = 1; w < st.drive.size(); ++w) {
        if (st.drive[w].last_tpdo_ns < st.drive[oldest].last_tpdo_ns) oldest = w;
      }
      why = "tpdo_stale node=" + std::to_string(nodes[oldest]) + " since_last_tpdo_ms=" +
            std::to_string((now - st.drive[oldest].last_tpdo_ns) / 1'000'000);
    }
    if (why.empty() && armed && rs == hal::Status::failed) why = "wheel_read_failed";
    if (!stopped && all_enabled && enabled_all_tick < 0) {
      enabled_all_tick = static_cast<int>(k);
      std::printf("master all-enabled t=%.3f\n", t);
    }
    if (!stopped && !why.empty()) {
      stopped = true;
      reason = why;
      std::printf("master safe-stop t=%.3f reason=%s\n", t, why.c_str());
      canopen::CanopenWheelBase::send_quick_stop_all(*bus, mc);
    }
    // Following: the previous tick's command against what the drives report now.
    if (!stopped && enabled_all_tick >= 0 && k > enabled_all_tick + 100) {
      for (int w = 0; w < hal::kWheels; ++w) {
        const auto i = static_cast<std::size_t>(w);
        const double e = std::fabs(st.velocity_radps[i] - prev.velocity_radps[i]);
        if (e > max_follow_err) max_follow_err = e;
        ++follow_samples;
        if (e > 0.5) ++follow_bad;
      }
    }
    prev = cmd;
    if (stopped) {
      cmd.request = hal::DriveRequest::quick_stop;
      cmd.velocity_radps = {};
    } else {
      const double v = amplitude * std::sin(2.0 * M_PI * t / 4.0);
      cmd.request = hal::DriveRequest::enable;
      cmd.velocity_radps = {v, -v, v, -v};
    }
    master.write(cmd);
    const std::uint64_t txf = master.counters().tx_failed;
    txfail_run = txf > last_tx_failed ? txfail_run + 1 : 0;
    last_tx_failed = txf;
    if (!stopped && txfail_run >= 3) {
      stopped = true;
      reason = "tx_loss";
      std::printf("master safe-stop t=%.3f reason=tx_loss tx_failed=%" PRIu64 "\n", t, txf);
    }
    std::fflush(stdout);
  }
  const hal::BusCounters bc = bus->counters();
  const canopen::MasterCounters& mcnt = master.counters();
  std::printf("master-summary ticks=%" PRId64 " syncs=%" PRIu64 " tx=%" PRIu64 " tx_dropped=%" PRIu64
              " tx_queue_full=%" PRIu64 " tx_failed=%" PRIu64 " rx=%" PRIu64 " rx_dropped=%" PRIu64
              " error_frames=%" PRIu64 " tpdo1=%" PRIu64 " emcys=%" PRIu64 " late_ticks=%" PRIu64
              " max_late_us=%" PRId64 " follow_samples=%" PRIu64 " follow_bad=%" PRIu64
              " max_follow_err_radps=%.3f result=%s\n",
              k, mcnt.syncs, bc.tx_frames, bc.tx_dropped, bc.tx_queue_full, mcnt.tx_failed,
              bc.rx_frames, bc.rx_dropped, bc.error_frames, mcnt.tpdo1, mcnt.emcys, late_ticks,
              max_late_ns / 1000, follow_samples, follow_bad, max_follow_err,
              stopped ? "safe_stop" : "ok");
  if (stopped) std::printf("master-summary-reason %s\n", reason.c_str());
  // Leave the drives disabled and stopped, as the firmware's shutdown does.
  hal::WheelCommand off;
  off.request = hal::DriveRequest::disable;
  for (int i = 0; i < 4; ++i) {
    master.write(off);
    clock.sleep_until_ns(clock.now_ns() + period);
  }
  canopen::CanopenWheelBase::send_nmt_stop_all(*bus);
  return 0;
}
