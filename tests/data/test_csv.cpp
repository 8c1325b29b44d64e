#include "tools/data/csv.hpp"

#include <gtest/gtest.h>

#include "data/support_tmpdir.hpp"

namespace tandem::data {
namespace {

using testing::fresh_dir;
using testing::write_text;

// The message of the DataError thrown by f, or "" when nothing is thrown.
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST(TrialCsv, RoundTrip) {
  const std::string p = fresh_dir("csv-rt") + "/t.csv";
  TrialCsv t;
  t.t_s = {0.0, 0.005, 0.01};
  t.position_m = {{0.1, 0.2, 0.75}, {0.100123, -0.2, 0.75}, {1.5, 2.5, -0.000001}};
  write_trial_csv(p, t);
  const TrialCsv r = read_trial_csv(p);
  ASSERT_EQ(r.t_s.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.t_s[i], t.t_s[i], 1e-12);
    for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(r.position_m[i][k], t.position_m[i][k], 5e-7);
  }
}

TEST(TrialCsv, ColumnsByNameInAnyOrderWithExtrasAndCrLf) {
  const std::string p = fresh_dir("csv-order") + "/t.csv";
  write_text(p, "frame,z_m,y_m,x_m,t_s\r\n1,0.7,0.2,0.1,0.0\r\n\r\n2,0.8,0.3,0.2,0.005\r\n");
  const TrialCsv r = read_trial_csv(p);
  ASSERT_EQ(r.t_s.size(), 2u);
  EXPECT_DOUBLE_EQ(r.position_m[1][0], 0.2);
  EXPECT_DOUBLE_EQ(r.position_m[1][2], 0.8);
  EXPECT_DOUBLE_EQ(r.t_s[1], 0.005);
}

TEST(TrialCsv, MissingColumnNamesFileLineAndColumn) {
  const std::string p = fresh_dir("csv-col") + "/trial_a.csv";
  write_text(p, "t_s,x_m,y_m\n0,1,2\n");
  const std::string e = error_of([&] { read_trial_csv(p); });
  EXPECT_NE(e.find(p + ":1:"), std::string::npos) << e;
  EXPECT_NE(e.find("missing column 'z_m'"), std::string::npos) << e;
}

TEST(TrialCsv, NonNumericValueNamesFileLineAndColumn) {
  const std::string p = fresh_dir("csv-num") + "/trial_b.csv";
  write_text(p, "t_s,x_m,y_m,z_m\n0,1,2,3\n0.005,1.0x,2,3\n");
  const std::string e = error_of([&] { read_trial_csv(p); });
  EXPECT_NE(e.find(p + ":3:"), std::string::npos) << e;
  EXPECT_NE(e.find("x_m"), std::string::npos) << e;
  EXPECT_NE(e.find("'1.0x'"), std::string::npos) << e;
  write_text(p, "t_s,x_m,y_m,z_m\n0,1,,3\n");
  EXPECT_NE(error_of([&] { read_trial_csv(p); }).find(p + ":2: column y_m"), std::string::npos);
  write_text(p, "t_s,x_m,y_m,z_m\n0,1,nan,3\n");
  EXPECT_NE(error_of([&] { read_trial_csv(p); }).find("finite number"), std::string::npos);
}

TEST(TrialCsv, NonMonotonicTimeNamesFileAndLine) {
  const std::string p = fresh_dir("csv-time") + "/trial_c.csv";
  write_text(p, "t_s,x_m,y_m,z_m\n0,1,2,3\n0.005,1,2,3\n0.005,1,2,3\n");
  const std::string e = error_of([&] { read_trial_csv(p); });
  EXPECT_NE(e.find(p + ":4:"), std::string::npos) << e;
  EXPECT_NE(e.find("strictly increasing"), std::string::npos) << e;
  write_text(p, "t_s,x_m,y_m,z_m\n0.01,1,2,3\n0.005,1,2,3\n");
  EXPECT_NE(error_of([&] { read_trial_csv(p); }).find(p + ":3:"), std::string::npos);
}

TEST(TrialCsv, WrongFieldCountAndMissingFile) {
  const std::string d = fresh_dir("csv-misc");
  write_text(d + "/t.csv", "t_s,x_m,y_m,z_m\n0,1,2,3,4\n");
  EXPECT_NE(error_of([&] { read_trial_csv(d + "/t.csv"); }).find(":2: 5 fields, expected 4"), std::string::npos);
  EXPECT_NE(error_of([&] { read_trial_csv(d + "/absent.csv"); }).find("absent.csv:0: cannot open"), std::string::npos);
  write_text(d + "/empty.csv", "\n\n");
  EXPECT_NE(error_of([&] { read_trial_csv(d + "/empty.csv"); }).find("empty file"), std::string::npos);
}

TEST(Manifest, RoundTripAndErrors) {
  const std::string d = fresh_dir("manifest");
  const std::vector<ManifestRow> rows = {{"trials/a.csv", 3, "forward", 1, "sighted", false},
                                         {"trials/b.csv", 4, "lift_forward", 2, "blindfolded", true}};
  write_manifest(d + "/manifest.csv", rows);
  const auto r = read_manifest(d + "/manifest.csv");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[1].file, "trials/b.csv");
  EXPECT_EQ(r[1].dyad, 4);
  EXPECT_EQ(r[1].task, "lift_forward");
  EXPECT_EQ(r[1].rep, 2);
  EXPECT_EQ(r[1].follower, "blindfolded");
  EXPECT_TRUE(r[1].bad);
  EXPECT_FALSE(r[0].bad);
  write_text(d + "/m2.csv", "file,dyad,task,rep,follower,bad\na.csv,x,forward,1,sighted,0\n");
  EXPECT_NE(error_of([&] { read_manifest(d + "/m2.csv"); }).find("m2.csv:2: column dyad = 'x', expected an integer"),
            std::string::npos);
  write_text(d + "/m3.csv", "file,dyad,task,rep,follower,bad\na.csv,1,forward,1,sighted,maybe\n");
  EXPECT_NE(error_of([&] { read_manifest(d + "/m3.csv"); }).find("m3.csv:2: column bad"), std::string::npos);
  write_text(d + "/m4.csv", "file,dyad,task,rep,bad\n");
  EXPECT_NE(error_of([&] { read_manifest(d + "/m4.csv"); }).find("m4.csv:1: missing column 'follower'"),
            std::string::npos);
}

TEST(Manifest, SplitColumnIsOptionalAndChecked) {
  const std::string d = fresh_dir("manifest-split");
  std::vector<ManifestRow> rows = {{"trials/a.csv", 3, "forward", 1, "sighted", false},
                                   {"trials/b.csv", 4, "forward", 1, "sighted", false}};
  rows[1].test = true;
  write_manifest(d + "/manifest.csv", rows);
  const auto r = read_manifest(d + "/manifest.csv");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_FALSE(r[0].test);
  EXPECT_TRUE(r[1].test);
  // Manifests written before the column existed hold development trials only.
  write_text(d + "/old.csv", "file,dyad,task,rep,follower,bad\na.csv,1,forward,1,sighted,0\n");
  EXPECT_FALSE(read_manifest(d + "/old.csv").at(0).test);
  write_text(d + "/bad.csv", "file,dyad,task,rep,follower,bad,split\na.csv,1,forward,1,sighted,0,holdout\n");
  EXPECT_NE(error_of([&] { read_manifest(d + "/bad.csv"); })
                .find("bad.csv:2: column split = 'holdout', expected dev or test"),
            std::string::npos);
}

}  // namespace
}  // namespace tandem::data
