#include "tools/data/import.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "data/support_tmpdir.hpp"
#include "estimator/reference_model.hpp"
#include "tools/data/bvh.hpp"
#include "tools/data/eval.hpp"

namespace tandem::data {
namespace {

const std::string kFixtures = "tests/data/import_fixtures/";

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  }
  return "(no error)";
}

// The shared recordings: $TANDEM_REAL_MOTION_DIR, ../shared/data/real-motion from the repository
// root, /work/shared/data/real-motion; "" when none exists.
std::string real_motion_dir() {
  std::vector<std::string> c;
  if (const char* e = std::getenv("TANDEM_REAL_MOTION_DIR")) c.emplace_back(e);
  c.emplace_back("../shared/data/real-motion");
  c.emplace_back("/work/shared/data/real-motion");
  for (const auto& d : c) {
    if (!d.empty() && std::filesystem::is_directory(d)) return d;
  }
  return "";
}

#define REQUIRE_REAL(dir)                                                                             \
  const std::string dir = real_motion_dir();                                                          \
  if (dir.empty()) GTEST_SKIP() << "no shared recordings (TANDEM_REAL_MOTION_DIR, ../shared/data/"    \
                                   "real-motion, /work/shared/data/real-motion all absent)"

CsvMapping mapping(const std::string& time, double rate, std::vector<std::array<std::string, 3>> markers) {
  CsvMapping m;
  m.time_column = time;
  m.rate_hz = rate;
  m.markers = std::move(markers);
  return m;
}

CleanOptions clean(const std::string& up = "z", const std::string& units = "m") {
  CleanOptions o;
  o.up = parse_up_axis(up);
  o.metres_per_unit = parse_length_unit(units);
  return o;
}

std::string write_csv(const std::string& tag, const std::string& text) {
  const std::string p = testing::fresh_dir(tag) + "/in.csv";
  testing::write_text(p, text);
  return p;
}

// ---- the shared recordings, one per format ----

TEST(ImportReal, KthBatonCsvAt120HzWithoutTimeColumn) {
  REQUIRE_REAL(dir);
  const auto t = import_csv(dir + "/kth-handover/sample_a/baton_pose_saved.csv",
                            mapping("", 120, {{"x", "y", "z"}}), clean());
  EXPECT_EQ(t.stats.rows_in, 801u);
  EXPECT_EQ(t.stats.rows_out, 801u);
  EXPECT_NEAR(t.stats.duration_s, 800.0 / 120.0, 1e-9);
  EXPECT_NEAR(t.stats.rate_hz, 120.0, 1e-6);
  EXPECT_DOUBLE_EQ(t.trial.t_s[1], 1.0 / 120.0);
  EXPECT_DOUBLE_EQ(t.trial.position_m[0][0], -0.256663918495);
  EXPECT_DOUBLE_EQ(t.trial.position_m[0][1], -0.483202695847);
  EXPECT_DOUBLE_EQ(t.trial.position_m[0][2], 0.837300658226);
}

TEST(ImportReal, PandaCsvWithTimeColumnAt700Hz) {
  REQUIRE_REAL(dir);
  const auto t = import_csv(dir + "/panda-comanip/symbol17_r1.csv",
                            mapping("t_s", 0, {{"x_m", "y_m", "z_m"}}), clean());
  EXPECT_EQ(t.stats.rows_in, 5520u);
  EXPECT_EQ(t.stats.rows_out, 5520u);
  EXPECT_EQ(t.stats.duplicates + t.stats.conflicting + t.stats.occluded + t.stats.jump_rows, 0u);
  EXPECT_NEAR(t.stats.rate_hz, 700.0, 0.05);
  EXPECT_NEAR(t.stats.duration_s, 5519.0 / 700.0, 1e-4);
  EXPECT_EQ(t.trial.t_s[0], 0.0);
  EXPECT_DOUBLE_EQ(t.trial.position_m[0][0], -0.520623);
  EXPECT_DOUBLE_EQ(t.trial.position_m[0][1], -0.252593);
  EXPECT_DOUBLE_EQ(t.trial.position_m[0][2], 0.258623);
}

TEST(ImportReal, CmuBvhRootYUpBecomesZUp) {
  REQUIRE_REAL(dir);
  const auto t = import_bvh(dir + "/cmu-mocap-131/131_01.bvh", clean("y"));
  EXPECT_EQ(t.stats.rows_in, 995u);
  EXPECT_EQ(t.stats.rows_out, 995u);
  EXPECT_NEAR(t.stats.rate_hz, 1.0 / 0.008333, 1e-6);
  EXPECT_NEAR(t.stats.duration_s, 994 * 0.008333, 1e-9);
  // First frame Xposition Yposition Zposition = 0.295202 0.953915 -1.913373 (Y up).
  EXPECT_DOUBLE_EQ(t.trial.position_m[0][0], -1.913373);
  EXPECT_DOUBLE_EQ(t.trial.position_m[0][1], 0.295202);
  EXPECT_DOUBLE_EQ(t.trial.position_m[0][2], 0.953915);  // pelvis height
}

TEST(ImportReal, ImportedRecordingsLoadAndEvaluate) {
  REQUIRE_REAL(dir);
  const std::string out = testing::fresh_dir("import-real");
  std::vector<std::pair<ManifestRow, TrialCsv>> added;
  added.push_back({{"trials/kth.csv", 0, "kth-handover", 1, "real", false},
                   import_csv(dir + "/kth-handover/sample_b/baton_pose_saved.csv",
                              mapping("", 120, {{"x", "y", "z"}}), clean())
                       .trial});
  added.push_back({{"trials/panda.csv", 1, "panda-comanip", 1, "real", false},
                   import_csv(dir + "/panda-comanip/symbol17_r2.csv", mapping("t_s", 0, {{"x_m", "y_m", "z_m"}}),
                              clean())
                       .trial});
  added.push_back({{"trials/cmu.csv", 2, "cmu-mocap-131", 1, "real", false},
                   import_bvh(dir + "/cmu-mocap-131/131_02.bvh", clean("y")).trial});
  write_imported(out, manifest_to_extend(out, false), added);
  const Dataset ds = load_dataset(out);
  ASSERT_EQ(ds.trials.size(), 3u);  // no gaps: one segment each
  EXPECT_EQ(ds.dropped_short, 0);
  // 120 Hz and 700 Hz onto the 200 Hz grid: durations preserved to a grid step.
  const auto warm = static_cast<std::size_t>(est::CausalFilter3{}.warmup_samples());
  EXPECT_NEAR(static_cast<double>(ds.trials[0].samples.size() + warm) * 0.005, 800.0 / 120.0, 0.006);
  EvalOptions o;
  o.whole = true;
  o.stride = 50;
  o.threads = 1;
  const EvalResult r = evaluate(ds, est::make_reference_model({}), o);
  ASSERT_FALSE(r.sets.empty());
  EXPECT_GT(r.sets[0].windows, 50u);
  for (const auto& per_predictor : r.sets[0].mse) {
    EXPECT_TRUE(std::isfinite(per_predictor[49]));
  }
  // The constant-velocity guess on real human motion is not perfect (or the data would be flat).
  EXPECT_GT(r.sets[0].mse[3][49], 1e-6);
}

// ---- crafted inputs ----

TEST(ImportCsv, MidpointOfTwoMarkersInMmWithYUpPreambleAndOccludedFields) {
  CsvMapping m = mapping("Time", 0, {{"LEFT_X", "LEFT_Y", "LEFT_Z"}, {"RIGHT_X", "RIGHT_Y", "RIGHT_Z"}});
  m.skip_lines = 2;
  const auto t = import_csv(kFixtures + "two_markers_mm_yup.csv", m, clean("y", "mm"));
  EXPECT_EQ(t.stats.rows_in, 5u);
  EXPECT_EQ(t.stats.occluded, 2u);  // an empty marker and a NaN field
  ASSERT_EQ(t.stats.rows_out, 3u);
  EXPECT_EQ(t.trial.t_s, (std::vector<double>{0.0, 0.01, 0.04}));
  // midpoint (200, 800, 300) mm, y up -> (z, x, y) = (0.3, 0.2, 0.8) m
  EXPECT_NEAR(t.trial.position_m[0][0], 0.3, 1e-12);
  EXPECT_NEAR(t.trial.position_m[0][1], 0.2, 1e-12);
  EXPECT_NEAR(t.trial.position_m[0][2], 0.8, 1e-12);
  EXPECT_NEAR(t.trial.position_m[2][0], 0.308, 1e-12);
  EXPECT_NEAR(t.stats.rate_hz, 100.0, 1e-6);
}

TEST(ImportCsv, ColumnsByIndexForRepeatedHeaderNames) {
  const std::string p = write_csv("idx", "t,X,Y,Z,X,Y,Z\n0,1,2,3,7,8,9\n0.5,1,2,3,7,8,9.5\n");
  const auto t = import_csv(p, mapping("t", 0, {{"#5", "#6", "#7"}}), clean());
  EXPECT_EQ(t.trial.position_m[1], (Vec3{7, 8, 9.5}));
  EXPECT_NE(error_of([&] { import_csv(p, mapping("t", 0, {{"#5", "#6", "#8"}}), clean()); })
                .find(p + ":1: column '#8' (--position), expected #1 .. #7"),
            std::string::npos);
}

TEST(ImportCsv, DuplicateTimestampsDroppedConflictsKeepTheFirst) {
  const std::string p = write_csv("dup", "t,x,y,z\n0,0,0,0\n0.01,1,0,0\n0.01,1,0,0\n0.02,2,0,0\n0.02,9,9,9\n"
                                         "0.02,2,0,0\n0.03,3,0,0\n,5,5,5\n");
  const auto t = import_csv(p, mapping("t", 0, {{"x", "y", "z"}}), clean("z", "mm"));
  EXPECT_EQ(t.stats.rows_in, 8u);
  EXPECT_EQ(t.stats.occluded, 1u);     // no time: nowhere to place the row
  EXPECT_EQ(t.stats.duplicates, 2u);   // repeats of the first row of their time
  EXPECT_EQ(t.stats.conflicting, 1u);  // (9, 9, 9) at 0.02
  ASSERT_EQ(t.stats.rows_out, 4u);
  EXPECT_EQ(t.trial.t_s, (std::vector<double>{0, 0.01, 0.02, 0.03}));
  EXPECT_DOUBLE_EQ(t.trial.position_m[2][0], 0.002);  // mm -> m, first of its time kept
}

// A walk at 1 m/s, 200 Hz, with the marker swapped for `len` frames at `at` (0.4 m away).
std::string walk_with_swap(std::size_t at, std::size_t len, bool comes_back) {
  std::ostringstream s;
  s << "time,px,py,pz\n";
  for (std::size_t k = 0; k < 400; ++k) {
    double x = 0.005 * static_cast<double>(k);
    if (k >= at && (k < at + len || !comes_back)) x += 0.4;
    s << 0.005 * static_cast<double>(k) << ',' << x << ",0.5,0.8\n";
  }
  return s.str();
}

TEST(ImportCsv, MarkerSwapThatComesBackIsRemovedAndInterpolatedByTheDataset) {
  const std::string p = write_csv("swap", walk_with_swap(200, 3, true));
  const auto t = import_csv(p, mapping("time", 0, {{"px", "py", "pz"}}), clean());
  EXPECT_EQ(t.stats.jump_runs, 1u);
  EXPECT_EQ(t.stats.jump_rows, 3u);
  ASSERT_EQ(t.stats.rows_out, 397u);
  EXPECT_NEAR(t.trial.t_s[200], 1.015, 1e-12);  // rows at 1.000 .. 1.010 s are gone
  for (std::size_t k = 0; k < t.trial.t_s.size(); ++k) EXPECT_NEAR(t.trial.position_m[k][0], t.trial.t_s[k], 1e-9);
  // The dataset bridges the 20 ms hole like any occlusion: one segment, frames repaired.
  const std::string out = testing::fresh_dir("swap-ds");
  write_imported(out, {}, {{{"trials/a.csv", 0, "walk", 1, "real", false}, t.trial}});
  const Dataset ds = load_dataset(out);
  EXPECT_EQ(ds.trials.size(), 1u);
  EXPECT_GT(ds.repaired_frames, 0u);
  // A single swapped frame; and none at all with a speed limit above the 80 m/s of the swap.
  const std::string one = write_csv("swap1", walk_with_swap(50, 1, true));
  const auto t1 = import_csv(one, mapping("time", 0, {{"px", "py", "pz"}}), clean());
  EXPECT_EQ(t1.stats.jump_rows, 1u);
  EXPECT_NEAR(t1.trial.t_s[50], 0.255, 1e-12);
  CleanOptions lax = clean();
  lax.max_speed_mps = 100;
  EXPECT_EQ(import_csv(one, mapping("time", 0, {{"px", "py", "pz"}}), lax).stats.jump_rows, 0u);
}

TEST(ImportCsv, StepThatDoesNotComeBackIsKeptAndLongRunsAreNotJumps) {
  const std::string p = write_csv("step", walk_with_swap(200, 0, false));
  const auto t = import_csv(p, mapping("time", 0, {{"px", "py", "pz"}}), clean());
  EXPECT_EQ(t.stats.jump_rows, 0u);
  EXPECT_EQ(t.stats.rows_out, 400u);
  // A swap lasting 0.5 s is longer than max_jump_s = 0.25 s: kept (two steps, not a jump).
  const std::string q = write_csv("longswap", walk_with_swap(100, 100, true));
  EXPECT_EQ(import_csv(q, mapping("time", 0, {{"px", "py", "pz"}}), clean()).stats.jump_rows, 0u);
  CleanOptions slow = clean();
  slow.max_jump_s = 0.6;
  EXPECT_EQ(import_csv(q, mapping("time", 0, {{"px", "py", "pz"}}), slow).stats.jump_rows, 100u);
}

TEST(ImportCsv, LongOcclusionSplitsTheTrialInTheDataset) {
  std::ostringstream s;
  s << "t,x,y,z\n";
  for (int k = 0; k < 1400; ++k) {
    const bool lost = k >= 600 && k < 700;  // 0.5 s of empty fields
    s << 0.005 * k << ',' << (lost ? "" : std::to_string(0.3 * std::sin(0.01 * k))) << ",0,"
      << (lost ? "nan" : "1") << '\n';
  }
  const std::string p = write_csv("gap", s.str());
  const auto t = import_csv(p, mapping("t", 0, {{"x", "y", "z"}}), clean());
  EXPECT_EQ(t.stats.occluded, 100u);
  const std::string out = testing::fresh_dir("gap-ds");
  write_imported(out, {}, {{{"trials/a.csv", 0, "sway", 1, "real", false}, t.trial}});
  const Dataset ds = load_dataset(out);
  ASSERT_EQ(ds.trials.size(), 2u);
  EXPECT_EQ(ds.trials[1].segment, 1);
}

TEST(ImportCsv, MalformedInputsNameFileLineAndExpectation) {
  const auto m = mapping("t", 0, {{"x", "y", "z"}});
  const std::string fields = write_csv("fields", "t,x,y,z\n0,1,2,3\n0.1,1,2\n");
  EXPECT_NE(error_of([&] { import_csv(fields, m, clean()); })
                .find(fields + ":3: 3 fields, expected 4 as in the header (line 1)"),
            std::string::npos);
  const std::string text = write_csv("text", "t,x,y,z\n0,1,2,3\n0.1,1,abc,3\n");
  EXPECT_NE(error_of([&] { import_csv(text, m, clean()); })
                .find(text + ":3: column 'y' (field 3) = 'abc', expected a finite number"),
            std::string::npos);
  const std::string inf = write_csv("inf", "t,x,y,z\n0,1,2,3\n0.1,1,inf,3\n");
  EXPECT_NE(error_of([&] { import_csv(inf, m, clean()); }).find(inf + ":3: column 'y'"), std::string::npos);
  const std::string back = write_csv("back", "t,x,y,z\n0,1,2,3\n0.2,1,2,3\n0.1,1,2,4\n");
  EXPECT_NE(error_of([&] { import_csv(back, m, clean()); })
                .find(back + ":4: time 0.1 s is before the previous row's 0.2 s (line 3), expected non-decreasing"),
            std::string::npos);
  const std::string cols = write_csv("cols", "t,x,y,z\n0,1,2,3\n");
  EXPECT_NE(error_of([&] { import_csv(cols, mapping("t", 0, {{"x", "y", "height"}}), clean()); })
                .find(cols + ":1: no column 'height' (--position), expected one of the header's columns: t,x,y,z"),
            std::string::npos);
  EXPECT_NE(error_of([&] { import_csv(cols, mapping("time", 0, {{"x", "y", "z"}}), clean()); })
                .find("no column 'time' (--time-column)"),
            std::string::npos);
  const std::string few = write_csv("few", "t,x,y,z\n0,1,2,3\n0.1,,2,3\n");
  EXPECT_NE(error_of([&] { import_csv(few, m, clean()); }).find("1 usable frames of 2 (1 occluded"),
            std::string::npos);
  EXPECT_NE(error_of([&] { import_csv("/nonexistent/x.csv", m, clean()); }).find("/nonexistent/x.csv:0: cannot open"),
            std::string::npos);
}

// ---- BVH ----

std::string tiny_bvh() {
  std::ifstream in(kFixtures + "tiny.bvh");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string bvh_with(const std::string& from, const std::string& to) {
  std::string b = tiny_bvh();
  const std::size_t at = b.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  b.replace(at, from.size(), to);
  const std::string p = testing::fresh_dir("bvh") + "/in.bvh";
  testing::write_text(p, b);
  return p;
}

TEST(ImportBvh, ChannelOrderFromTheChannelsLineUnitsAndYUp) {
  const BvhRootMotion m = read_bvh_root(kFixtures + "tiny.bvh");
  EXPECT_EQ(m.root_name, "Hips");
  EXPECT_EQ(m.channels, 9u);
  ASSERT_EQ(m.position.size(), 3u);
  EXPECT_EQ(m.position[0], (Vec3{10, 20, 30}));  // CHANNELS Zposition Xposition Yposition
  EXPECT_EQ(m.line[0], 19u);
  const auto t = import_bvh(kFixtures + "tiny.bvh", clean("y", "cm"));
  EXPECT_NEAR(t.trial.position_m[0][0], 0.30, 1e-12);  // (z, x, y)
  EXPECT_NEAR(t.trial.position_m[0][1], 0.10, 1e-12);
  EXPECT_NEAR(t.trial.position_m[0][2], 0.20, 1e-12);
  EXPECT_NEAR(t.trial.t_s[2], 0.02, 1e-15);
  EXPECT_NEAR(t.stats.rate_hz, 100.0, 1e-9);
}

TEST(ImportBvh, MalformedFilesNameLineAndExpectation) {
  const std::string trunc = bvh_with("32 12 22 0 0 0 1 2 3\n", "");
  EXPECT_NE(error_of([&] { read_bvh_root(trunc); }).find(":20: file ends after 2 of 3 frames, expected 3"),
            std::string::npos);
  const std::string cut = bvh_with("32 12 22 0 0 0 1 2 3\n", "32 12 22 0");
  EXPECT_NE(error_of([&] { read_bvh_root(cut); }).find(cut + ":21: 4 values, expected 9"), std::string::npos);
  const std::string motion = bvh_with("MOTION\nFrames: 3\nFrame Time: 0.01\n30 10 20 0 0 0 1 2 3\n31 11 21 0 0 0 1 2 3\n32 12 22 0 0 0 1 2 3\n", "");
  EXPECT_NE(error_of([&] { read_bvh_root(motion); }).find("end of file after the hierarchy, expected MOTION"),
            std::string::npos);
  const std::string frame_time = bvh_with("Frame Time: 0.01\n", "");
  EXPECT_NE(error_of([&] { read_bvh_root(frame_time); })
                .find(frame_time + ":18: '30 10 20 0 0 0 1 2 3', expected 'Frame Time: SECONDS'"),
            std::string::npos);
  const std::string zero_time = bvh_with("Frame Time: 0.01", "Frame Time: 0");
  EXPECT_NE(error_of([&] { read_bvh_root(zero_time); }).find(":18: 'Frame Time: 0'"), std::string::npos);
  const std::string frames = bvh_with("Frames: 3\n", "");
  EXPECT_NE(error_of([&] { read_bvh_root(frames); }).find(":17: 'Frame Time: 0.01', expected 'Frames: N'"),
            std::string::npos);
  const std::string no_pos = bvh_with("CHANNELS 6 Zposition Xposition Yposition", "CHANNELS 6 Zrotation Xrotation Yrotation");
  EXPECT_NE(error_of([&] { read_bvh_root(no_pos); })
                .find(no_pos + ":5: root joint 'Hips' has no Xposition channel, expected CHANNELS with Xposition"),
            std::string::npos);
  const std::string bad_channel = bvh_with("Zposition Xposition", "Zpos Xposition");
  EXPECT_NE(error_of([&] { read_bvh_root(bad_channel); }).find(":5: channel 'Zpos', expected one of"),
            std::string::npos);
  const std::string value = bvh_with("31 11 21", "31 1x1 21");
  EXPECT_NE(error_of([&] { read_bvh_root(value); }).find(value + ":20: field 2 = '1x1', expected a finite number"),
            std::string::npos);
  const std::string extra = bvh_with("Frames: 3", "Frames: 2");
  EXPECT_NE(error_of([&] { read_bvh_root(extra); }).find(":21: more frame lines than 'Frames: 2'"), std::string::npos);
  const std::string brace = bvh_with("\t}\n}\nMOTION", "\t}\nMOTION");
  EXPECT_NE(error_of([&] { read_bvh_root(brace); }).find(":15: hierarchy ends here, expected '}'"), std::string::npos);
  const std::string header = bvh_with("HIERARCHY", "HIERARCHIE");
  EXPECT_NE(error_of([&] { read_bvh_root(header); }).find(header + ":1: 'HIERARCHIE', expected HIERARCHY"),
            std::string::npos);
}

// ---- axes, units, options, dataset writing ----

TEST(ImportAxes, EveryUpAxisIsARotationOntoZUp) {
  EXPECT_EQ(to_z_up({1, 2, 3}, parse_up_axis("z")), (Vec3{1, 2, 3}));
  EXPECT_EQ(to_z_up({1, 2, 3}, parse_up_axis("y")), (Vec3{3, 1, 2}));
  EXPECT_EQ(to_z_up({1, 2, 3}, parse_up_axis("x")), (Vec3{2, 3, 1}));
  EXPECT_EQ(to_z_up({1, 2, 3}, parse_up_axis("-y")), (Vec3{3, -1, -2}));
  EXPECT_EQ(to_z_up({1, 2, 3}, parse_up_axis("-z")), (Vec3{1, -2, -3}));
  for (const char* a : {"x", "y", "z", "-x", "-y", "-z", "+Y"}) {
    const UpAxis up = parse_up_axis(a);
    const Vec3 ex = to_z_up({1, 0, 0}, up), ey = to_z_up({0, 1, 0}, up), ez = to_z_up({0, 0, 1}, up);
    const Vec3 cross{ex[1] * ey[2] - ex[2] * ey[1], ex[2] * ey[0] - ex[0] * ey[2], ex[0] * ey[1] - ex[1] * ey[0]};
    EXPECT_EQ(cross, ez) << a << ": not right-handed";
    Vec3 up_in{};
    up_in[static_cast<std::size_t>(up.axis)] = up.negated ? -1 : 1;
    EXPECT_EQ(to_z_up(up_in, up), (Vec3{0, 0, 1})) << a;
  }
  EXPECT_NE(error_of([] { parse_up_axis("w"); }).find("--up: 'w', expected an axis x, y or z"), std::string::npos);
  EXPECT_NE(error_of([] { parse_up_axis("-"); }).find("expected an axis"), std::string::npos);
  EXPECT_NE(error_of([] { parse_length_unit("ft"); }).find("--units: 'ft', expected a length unit m, cm, mm or in"),
            std::string::npos);
  EXPECT_DOUBLE_EQ(parse_length_unit("in"), 0.0254);
}

TEST(ImportDataset, AppendAddsRowsAndRefusesCollisions) {
  const std::string out = testing::fresh_dir("append");
  TrialCsv t;
  t.t_s = {0, 0.0000016, 1};
  t.position_m = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}};
  write_imported(out, manifest_to_extend(out, false), {{{"trials/a.csv", 0, "x", 1, "real", false}, t}});
  EXPECT_EQ(read_trial_csv(out + "/trials/a.csv").t_s[1], 0.000002);  // written with 1 us resolution
  EXPECT_NE(error_of([&] { manifest_to_extend(out, false); })
                .find(out + "/manifest.csv:0: exists, expected a new dataset directory (--append"),
            std::string::npos);
  const auto existing = manifest_to_extend(out, true);
  ASSERT_EQ(existing.size(), 1u);
  EXPECT_NE(error_of([&] { write_imported(out, existing, {{{"trials/a.csv", 1, "x", 1, "real", false}, t}}); })
                .find("trial 'trials/a.csv' exists already, expected a new trial name (--name)"),
            std::string::npos);
  EXPECT_NE(error_of([&] { write_imported(out, existing, {{{"trials/b.csv", 1, "x,y", 1, "real", false}, t}}); })
                .find("task = 'x,y', expected a non-empty name without commas"),
            std::string::npos);
  write_imported(out, existing, {{{"trials/b.csv", 1, "y", 2, "real", false}, t}});
  const auto rows = read_manifest(out + "/manifest.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].file, "trials/b.csv");
  EXPECT_EQ(rows[1].rep, 2);
}

}  // namespace
}  // namespace tandem::data
