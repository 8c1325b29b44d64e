#pragma once
#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>

#include "app/config.hpp"
#include "hal/spsc_ring.hpp"

namespace tandem::app {

// One CSV row per tick. Plain data so the loop fills it with stores only.
struct TelemetryRow {
  std::uint64_t tick = 0;
  double time_s = 0;
  std::array<float, 3> table_velocity_mps{};   // measured (state estimate), world frame
  std::array<float, 3> table_accel_mps2{};
  std::array<float, 3> predicted_velocity_mps{};  // estimator, at the feed-forward horizon
  float guard_weight = 0;          // run-time guard: mean blend weight (0 = constant velocity)
  std::uint8_t guard_fallback = 0;  // 1 while the guard's hard fallback is on
  float guard_risk_scale = 1;       // the guard's risk budget on the deviation (1 = not limited)
  std::array<float, 3> reference_velocity_mps{};  // leader's true velocity when known (sim)
  std::array<float, 3> base_command{};            // vx, vy [m/s], wz [rad/s]
  std::array<float, 3> base_measured{};           // from odometry
  std::array<float, 4> wheel_command_radps{};
  std::array<float, 2> interaction_force_n{};     // per arm, effort-based estimate
  std::array<float, 2> max_abs_effort_nm{};       // per arm
  std::uint8_t safety_state = 0;
  std::uint8_t intent_used = 0;   // 1 when the prediction fed forward this tick
  std::uint32_t fault_count = 0;  // latched faults
  float wakeup_latency_us = 0;
  float prev_compute_us = 0;  // the previous tick's (this one is still running)
  std::uint32_t overruns = 0;
  float tank_energy_j = 0;  // the energy tank of the intent term (control/energy_tank.hpp)
  float tank_scale = 1;     // its factor on the feed-forward this tick (1 = untouched)
  float lift_m = 0;         // the arms' hold above the start pose (control/arm_lift.hpp)
  float force_z_n = 0;      // both grippers' upward force on the table (what the lift regulates)
};

// The column names, in the order write_row() prints them.
const char* telemetry_csv_header();
// Formats one row (no trailing newline) into buf; returns the length (truncated to size-1).
int format_row(const TelemetryRow& r, char* buf, int size);

// Lock-free ring from the loop to a logger thread that writes the CSV file. The loop calls
// push() only; it never waits unless on_full == wait (lockstep simulation only).
class TelemetryLogger {
 public:
  TelemetryLogger(std::size_t ring_rows, OnRingFull on_full);
  ~TelemetryLogger();
  TelemetryLogger(const TelemetryLogger&) = delete;
  TelemetryLogger& operator=(const TelemetryLogger&) = delete;

  // Opens `path` (empty: rows are consumed and counted but not written) and starts the thread.
  bool start(const std::string& path, std::string& error);
  void push(const TelemetryRow& row);
  // Drains the ring, flushes and closes the file, joins the thread. Idempotent.
  void stop();

  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t written() const { return written_.load(std::memory_order_relaxed); }

 private:
  void run();
  void drain();

  hal::SpscRing<TelemetryRow> ring_;
  OnRingFull on_full_;
  std::FILE* file_ = nullptr;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> written_{0};
};

}  // namespace tandem::app
