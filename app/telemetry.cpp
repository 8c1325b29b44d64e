#include "app/telemetry.hpp"

#include <chrono>
#include <cstring>

namespace tandem::app {

const char* telemetry_csv_header() {
  return "tick,time_s,vx_mps,vy_mps,vz_mps,ax_mps2,ay_mps2,az_mps2,"
         "pred_vx_mps,pred_vy_mps,pred_vz_mps,guard_weight,guard_fallback,"
         "ref_vx_mps,ref_vy_mps,ref_vz_mps,"
         "cmd_vx_mps,cmd_vy_mps,cmd_wz_radps,base_vx_mps,base_vy_mps,base_wz_radps,"
         "wheel_fl_radps,wheel_fr_radps,wheel_rl_radps,wheel_rr_radps,"
         "force_left_n,force_right_n,effort_left_nm,effort_right_nm,"
         "safety_state,intent_used,fault_count,wakeup_latency_us,prev_compute_us,overruns,"
         "tank_energy_j,tank_scale,guard_risk_scale,lift_m,force_z_n";
}

int format_row(const TelemetryRow& r, char* buf, int size) {
  const auto d = [](float f) { return static_cast<double>(f); };
  const int n = std::snprintf(
      buf, static_cast<std::size_t>(size),
      "%llu,%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f,%u,%.6g,%.6g,%.6g,"
      "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,"
      "%u,%u,%u,%.1f,%.1f,%u,%.4g,%.4g,%.4g,%.6g,%.6g",
      static_cast<unsigned long long>(r.tick), r.time_s, d(r.table_velocity_mps[0]),
      d(r.table_velocity_mps[1]), d(r.table_velocity_mps[2]), d(r.table_accel_mps2[0]),
      d(r.table_accel_mps2[1]), d(r.table_accel_mps2[2]), d(r.predicted_velocity_mps[0]),
      d(r.predicted_velocity_mps[1]), d(r.predicted_velocity_mps[2]), d(r.guard_weight),
      unsigned{r.guard_fallback}, d(r.reference_velocity_mps[0]), d(r.reference_velocity_mps[1]),
      d(r.reference_velocity_mps[2]), d(r.base_command[0]), d(r.base_command[1]),
      d(r.base_command[2]), d(r.base_measured[0]), d(r.base_measured[1]), d(r.base_measured[2]),
      d(r.wheel_command_radps[0]), d(r.wheel_command_radps[1]), d(r.wheel_command_radps[2]),
      d(r.wheel_command_radps[3]), d(r.interaction_force_n[0]), d(r.interaction_force_n[1]),
      d(r.max_abs_effort_nm[0]), d(r.max_abs_effort_nm[1]), unsigned{r.safety_state},
      unsigned{r.intent_used}, static_cast<unsigned>(r.fault_count), d(r.wakeup_latency_us),
      d(r.prev_compute_us), static_cast<unsigned>(r.overruns), d(r.tank_energy_j), d(r.tank_scale),
      d(r.guard_risk_scale), d(r.lift_m), d(r.force_z_n));
  if (n < 0) return 0;
  return n < size ? n : size - 1;
}

TelemetryLogger::TelemetryLogger(std::size_t ring_rows, OnRingFull on_full)
    : ring_(ring_rows), on_full_(on_full) {}

TelemetryLogger::~TelemetryLogger() { stop(); }

bool TelemetryLogger::start(const std::string& path, std::string& error) {
  if (!path.empty()) {
    file_ = std::fopen(path.c_str(), "w");
    if (file_ == nullptr) {
      error = path + ": cannot open the telemetry log for writing: " + std::strerror(errno);
      return false;
    }
    std::setvbuf(file_, nullptr, _IOFBF, 1 << 16);
    std::fputs(telemetry_csv_header(), file_);
    std::fputc('\n', file_);
  }
  thread_ = std::thread([this] { run(); });
  return true;
}

void TelemetryLogger::push(const TelemetryRow& row) {
  if (ring_.try_push(row)) return;
  if (on_full_ == OnRingFull::wait) {
    // Lockstep simulation only (config validation enforces it): simulated time does not move
    // while we wait, so completeness wins over latency here.
    while (!ring_.try_push(row)) std::this_thread::yield();
    return;
  }
  dropped_.fetch_add(1, std::memory_order_relaxed);
}

void TelemetryLogger::drain() {
  TelemetryRow row;
  char line[1024];
  while (ring_.try_pop(row)) {
    if (file_ != nullptr) {
      const int n = format_row(row, line, static_cast<int>(sizeof line) - 1);
      line[n] = '\n';
      std::fwrite(line, 1, static_cast<std::size_t>(n) + 1, file_);
    }
    written_.fetch_add(1, std::memory_order_relaxed);
  }
}

void TelemetryLogger::run() {
  while (!stop_.load(std::memory_order_acquire)) {
    drain();
    // The logger is not on the real-time path; wall-time polling keeps it simple and cheap.
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  drain();
}

void TelemetryLogger::stop() {
  if (thread_.joinable()) {
    stop_.store(true, std::memory_order_release);
    thread_.join();
  }
  if (file_ != nullptr) {
    std::fflush(file_);
    std::fclose(file_);
    file_ = nullptr;
  }
}

}  // namespace tandem::app
