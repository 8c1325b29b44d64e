#pragma once
// Shared by the closed-loop app tests: a System on the sim backend built from config/sim.yaml
// with test overrides, and a hook that runs a lambda-free callback at chosen ticks.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>

#include "app/config.hpp"
#include "app/sim/sim_backend.hpp"
#include "app/system.hpp"

namespace tandem::app::testing {

inline Config sim_config(const std::string& task, double duration_s,
                         ctrl::ControlMode mode = ctrl::ControlMode::follow) {
  ConfigResult r = load_config_file("config/sim.yaml");
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0]);
  Config c = r.config;
  c.sim.task = task;
  c.sim.duration_s = duration_s;
  c.control.mode = mode;
  c.telemetry.log_path.clear();
  return c;
}

inline std::unique_ptr<System> make_system(const Config& c) {
  std::string error;
  auto sys = System::create(c, false, error);
  EXPECT_TRUE(sys) << error;
  if (!sys) return nullptr;
  EXPECT_TRUE(sys->start(error)) << error;
  return sys;
}

inline sim::SimRobot& robot_of(System& sys) {
  return static_cast<SimBackend&>(sys.backend()).robot();
}

inline bool has_fault(const System& sys, const char* name, std::uint64_t* tick = nullptr) {
  auto& s = const_cast<System&>(sys).safety();
  for (int i = 0; i < s.fault_count(); ++i) {
    if (std::string(s.fault_at(i).name) == name) {
      if (tick != nullptr) *tick = s.fault_at(i).tick;
      return true;
    }
  }
  return false;
}

inline std::string fault_list(System& sys) {
  std::string out;
  for (const auto& f : sys.summary().faults) out += f + "; ";
  return out.empty() ? "none" : out;
}

}  // namespace tandem::app::testing
