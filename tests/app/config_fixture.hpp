#pragma once
// Shared by the config tests: the one error a config text must give.
#include <gtest/gtest.h>

#include <string>

#include "app/config.hpp"

namespace tandem::app::testing {

inline std::string only_error(const std::string& yaml) {
  const auto r = load_config_string(yaml, "t.yaml");
  EXPECT_EQ(r.errors.size(), 1u) << (r.errors.empty() ? "" : r.errors[0]);
  return r.errors.empty() ? std::string() : r.errors[0];
}

}  // namespace tandem::app::testing
