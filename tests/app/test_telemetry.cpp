#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "app/telemetry.hpp"

using tandem::app::OnRingFull;
using tandem::app::TelemetryLogger;
using tandem::app::TelemetryRow;

namespace {
std::string temp_path(const char* name) {
  return std::string("/tmp/tandem_test_") + std::to_string(getpid()) + "_" + name;
}
int count_commas(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == ',';
  return n;
}
}  // namespace

TEST(Telemetry, HeaderAndRowHaveTheSameColumns) {
  TelemetryRow r;
  r.tick = 7;
  r.table_velocity_mps = {0.5f, -0.25f, 0.0f};
  r.safety_state = 2;
  char buf[1024];
  const int n = tandem::app::format_row(r, buf, sizeof buf);
  ASSERT_GT(n, 0);
  const std::string row(buf, static_cast<std::size_t>(n));
  EXPECT_EQ(count_commas(row), count_commas(tandem::app::telemetry_csv_header()));
  EXPECT_EQ(row.rfind("7,0.000000,0.5,-0.25,0,", 0), 0u) << row;
}

TEST(Telemetry, EveryPushedRowIsWrittenInOrder) {
  const std::string path = temp_path("order.csv");
  {
    TelemetryLogger log(64, OnRingFull::wait);
    std::string err;
    ASSERT_TRUE(log.start(path, err)) << err;
    for (std::uint64_t i = 0; i < 5000; ++i) {
      TelemetryRow r;
      r.tick = i;
      log.push(r);
    }
    log.stop();
    EXPECT_EQ(log.dropped(), 0u);
    EXPECT_EQ(log.written(), 5000u);
  }
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, tandem::app::telemetry_csv_header());
  std::uint64_t expect = 0;
  while (std::getline(in, line)) {
    EXPECT_EQ(std::stoull(line.substr(0, line.find(','))), expect);
    ++expect;
  }
  EXPECT_EQ(expect, 5000u);
  std::remove(path.c_str());
}

TEST(Telemetry, FullRingDropsAndCountsInsteadOfWaiting) {
  TelemetryLogger log(16, OnRingFull::drop);
  // Not started: nothing consumes, so the 17th row onwards must be dropped, not waited for.
  TelemetryRow r;
  for (int i = 0; i < 100; ++i) log.push(r);
  EXPECT_EQ(log.dropped(), 84u);
}

TEST(Telemetry, UnwritableLogNamesThePath) {
  TelemetryLogger log(16, OnRingFull::drop);
  std::string err;
  EXPECT_FALSE(log.start("/nonexistent/dir/x.csv", err));
  EXPECT_NE(err.find("/nonexistent/dir/x.csv: cannot open"), std::string::npos) << err;
}
