#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>

#include "data/support_tmpdir.hpp"
#include "estimator/baselines.hpp"
#include "estimator/guarded_predictor.hpp"
#include "estimator/iterated_predictor.hpp"
#include "estimator/reference_model.hpp"
#include "tools/data/eval.hpp"
#include "tools/data/synth.hpp"

namespace tandem::data {
namespace {

// Just enough JSON to check the results file: objects, arrays, numbers, strings.
struct Json {
  std::map<std::string, Json> object;
  std::vector<double> numbers;
  bool is_object = false;
};

class Parser {
 public:
  explicit Parser(const std::string& s) : s_(s) {}
  Json value() {
    ws();
    Json j;
    if (peek() == '{') {
      j.is_object = true;
      ++i_;
      ws();
      if (peek() == '}') return ++i_, j;
      while (true) {
        ws();
        const std::string key = string();
        ws();
        expect(':');
        EXPECT_EQ(j.object.count(key), 0u) << "duplicate key " << key;
        j.object[key] = value();
        ws();
        if (peek() == ',') {
          ++i_;
          continue;
        }
        expect('}');
        return j;
      }
    }
    if (peek() != '[') {  // a bare number (the baseline_fit block)
      std::size_t used = 0;
      j.numbers.push_back(std::stod(s_.substr(i_), &used));
      i_ += used;
      return j;
    }
    expect('[');
    ws();
    if (peek() == ']') return ++i_, j;
    while (true) {
      ws();
      std::size_t used = 0;
      j.numbers.push_back(std::stod(s_.substr(i_), &used));
      i_ += used;
      ws();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      expect(']');
      return j;
    }
  }
  bool at_end() {
    ws();
    return i_ == s_.size();
  }

 private:
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void ws() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void expect(char c) {
    if (peek() != c) throw std::runtime_error(std::string("expected ") + c + " at " + std::to_string(i_));
    ++i_;
  }
  std::string string() {
    expect('"');
    const std::size_t end = s_.find('"', i_);
    std::string out = s_.substr(i_, end - i_);
    i_ = end + 1;
    return out;
  }
  const std::string& s_;
  std::size_t i_ = 0;
};

class Eval : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SynthOptions o;
    o.dyads = 2;
    o.reps = 1;
    o.test_dyads = 0;
    dir_ = new std::string(testing::fresh_dir("eval"));
    synth_dataset(*dir_, o);
    ds_ = new Dataset(load_dataset(*dir_));
    // A quarter of the trials (both dyads keep some) keeps the test fast under the sanitizers.
    std::vector<TrialSamples> keep;
    for (std::size_t i = 0; i < ds_->trials.size(); i += 4) keep.push_back(ds_->trials[i]);
    ds_->trials = std::move(keep);
    model_ = new est::ModelFile(est::make_reference_model({}));
  }
  static void TearDownTestSuite() {
    delete ds_;
    delete model_;
    delete dir_;
  }
  static std::string* dir_;
  static Dataset* ds_;
  static est::ModelFile* model_;
};
std::string* Eval::dir_ = nullptr;
Dataset* Eval::ds_ = nullptr;
est::ModelFile* Eval::model_ = nullptr;

TEST_F(Eval, ResultsJsonHasExactlyTheAgreedShape) {
  EvalOptions o;
  o.stride = 80;
  const EvalResult r = evaluate(*ds_, *model_, o);
  const std::string out = testing::fresh_dir("eval-out");
  write_outputs(out, r, trace_predictions(ds_->trials[0], *model_));
  std::ifstream in(out + "/results.json");
  std::ostringstream buf;
  buf << in.rdbuf();
  const std::string text = buf.str();
  Parser p(text);
  const Json j = p.value();
  EXPECT_TRUE(p.at_end());
  ASSERT_TRUE(j.is_object);
  ASSERT_EQ(j.object.size(), 4u);
  std::vector<const char*> preds(kPredictorNames.begin(), kPredictorNames.end());
  preds.insert(preds.end(), kBaselineNames.begin(), kBaselineNames.end());
  for (const char* set : {"train", "val", "val_noise"}) {
    ASSERT_EQ(j.object.count(set), 1u) << set;
    const Json& s = j.object.at(set);
    ASSERT_EQ(s.object.size(), 8u);
    for (const char* pred : preds) {
      ASSERT_EQ(s.object.count(pred), 1u) << pred;
      const Json& m = s.object.at(pred);
      ASSERT_EQ(m.object.size(), 1u);
      ASSERT_EQ(m.object.count("mse"), 1u);
      const auto& v = m.object.at("mse").numbers;
      ASSERT_EQ(v.size(), 100u);
      for (double x : v) EXPECT_GE(x, 0.0);
    }
  }
  ASSERT_EQ(j.object.count("baseline_fit"), 1u);
  const Json& fit = j.object.at("baseline_fit");
  ASSERT_EQ(fit.object.size(), 3u);
  EXPECT_EQ(fit.object.at("train_dyads").numbers.size(), r.train_dyads.size());
  for (const char* which : {"clean", "noisy"}) {
    ASSERT_EQ(fit.object.count(which), 1u) << which;
    const Json& c = fit.object.at(which);
    EXPECT_EQ(c.object.at("fitted").numbers, std::vector<double>{1.0});
    EXPECT_GT(c.object.at("windows").numbers.at(0), 0.0);
    for (const char* k : {"kalman_cv", "kalman_ca"}) {
      const Json& kf = c.object.at(k);
      ASSERT_EQ(kf.object.size(), 4u) << k;
      for (const char* f : {"q_psd", "r_var_mps2", "q_over_r", "fit_mse"})
        EXPECT_GT(kf.object.at(f).numbers.at(0), 0.0);
    }
    const Json& pf = c.object.at("poly_fit");
    EXPECT_GE(pf.object.at("degree").numbers.at(0), 0.0);
    EXPECT_GE(pf.object.at("span_samples").numbers.at(0), 2.0);
    EXPECT_EQ(pf.object.count("fit_mse"), 1u);
  }
  for (const char* f : {"mse_train.csv", "mse_val.csv", "mse_val_noise.csv", "trace_measured.csv", "trace_predicted.csv"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
}

TEST_F(Eval, ConstantVelocityCurveMatchesAnIndependentComputation) {
  EvalOptions o;
  o.stride = 50;
  const EvalResult r = evaluate(*ds_, *model_, o);
  const Split split = split_by_dyad(*ds_, o.split_seed, 0.75);
  const auto windows = index_windows(*ds_, split.val, est::kMaxHorizon, o.stride);
  ASSERT_EQ(r.sets[1].name, "val");
  ASSERT_EQ(r.sets[1].windows, windows.size());
  std::array<double, est::kMaxHorizon> want{};
  for (const WindowRef& w : windows) {
    const auto& s = ds_->trials[w.trial].samples;
    const est::Sample& last = s[w.start + est::kWindow - 1];
    for (std::size_t h = 0; h < want.size(); ++h) {
      for (std::size_t c = 0; c < 3; ++c) {
        const double e = static_cast<double>(s[w.start + est::kWindow + h][c]) - static_cast<double>(last[c]);
        want[h] += e * e / (3.0 * static_cast<double>(windows.size()));
      }
    }
  }
  for (std::size_t h = 0; h < want.size(); ++h) EXPECT_NEAR(r.sets[1].mse[3][h], want[h], 1e-9 + 1e-9 * want[h]);
  // Noise on the inputs only makes the short horizons worse; the targets stay clean.
  EXPECT_GT(r.sets[2].mse[3][0], 2.0 * r.sets[1].mse[3][0]);
  EXPECT_GT(r.sets[2].mse[2][49], r.sets[1].mse[2][49]);
}

TEST_F(Eval, WholeModeAndThreadCountDoNotChangeNumbers) {
  EvalOptions o;
  o.stride = 120;
  o.whole = true;
  o.threads = 1;
  const EvalResult a = evaluate(*ds_, *model_, o);
  o.threads = 2;
  const EvalResult b = evaluate(*ds_, *model_, o);
  ASSERT_EQ(a.sets.size(), 2u);
  EXPECT_EQ(a.sets[0].name, "all");
  EXPECT_EQ(a.sets[1].name, "all_noise");
  EXPECT_EQ(results_json(a), results_json(b));
  EXPECT_EQ(a.sets[0].windows, index_windows(*ds_, [&] {
                                 std::vector<std::size_t> all(ds_->trials.size());
                                 for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
                                 return all;
                               }(), est::kMaxHorizon, o.stride).size());
}

TEST_F(Eval, TestDyadsAreScoredAsTheirOwnSets) {
  Dataset ds = *ds_;
  EvalOptions o;
  o.stride = 120;
  ASSERT_EQ(evaluate(ds, *model_, o).sets.size(), 3u);  // no test trials: no test sets
  // A copy of one trial as a held-out dyad.
  TrialSamples t = ds.trials[0];
  t.dyad = 99;
  t.test = true;
  ds.trials.push_back(t);
  const EvalResult r = evaluate(ds, *model_, o);
  ASSERT_EQ(r.sets.size(), 5u);
  EXPECT_EQ(r.test_dyads, std::vector<int>{99});
  EXPECT_EQ(r.sets[3].name, "test");
  EXPECT_EQ(r.sets[4].name, "test_noise");
  EXPECT_EQ(r.sets[3].windows, index_windows(ds, {ds.trials.size() - 1}, est::kMaxHorizon, o.stride).size());
  // The train and validation sets do not change when a test dyad is added.
  EXPECT_EQ(r.sets[0].windows, evaluate(*ds_, *model_, o).sets[0].windows);
  // Only the asked-for sets, with the same numbers.
  o.only_sets = {"test"};
  const EvalResult only = evaluate(ds, *model_, o);
  ASSERT_EQ(only.sets.size(), 1u);
  EXPECT_EQ(only.sets[0].name, "test");
  EXPECT_EQ(only.sets[0].mse, r.sets[3].mse);
}

// The runtime row is whatever the factory builds, streamed as the tick streams it: a constant
// velocity there must reproduce the const_vel row exactly, and the fixed rows do not change.
TEST_F(Eval, RuntimeRowIsTheFactorysPredictorAndLeavesTheOtherRowsAlone) {
  EvalOptions o;
  o.stride = 120;
  o.whole = true;
  const EvalResult plain = evaluate(*ds_, *model_, o);
  o.runtime = [] { return std::make_shared<est::ConstVelPredictor>(); };
  const EvalResult with = evaluate(*ds_, *model_, o);
  ASSERT_FALSE(plain.sets[0].runtime_mse.has_value());
  for (std::size_t i = 0; i < with.sets.size(); ++i) {
    ASSERT_TRUE(with.sets[i].runtime_mse.has_value());
    EXPECT_EQ(with.sets[i].mse, plain.sets[i].mse);
    EXPECT_EQ(*with.sets[i].runtime_mse, with.sets[i].mse[3]);
  }
  const std::string json = results_json(with);
  EXPECT_NE(json.find("\"runtime\": {\"mse\": ["), std::string::npos);
  EXPECT_EQ(results_json(plain).find("runtime"), std::string::npos);
  ASSERT_EQ(curves(with.sets[0]).size(), 9u);
  EXPECT_STREQ(curves(with.sets[0]).back().first, kRuntimeName);
}

// A guarded (untrained reference) network, streamed every sample: deterministic across thread
// counts, its mean over h 1..50 close to constant velocity's and far below the network's.
TEST_F(Eval, GuardedRuntimeRowIsDeterministicAndNoWorseThanConstantVelocity) {
  EvalOptions o;
  o.stride = 120;
  o.whole = true;
  o.threads = 1;
  const est::ModelFile model = *model_;
  o.runtime = [model] {
    return std::make_shared<est::GuardedPredictor>(std::make_unique<est::FloatIteratedPredictor>(model.weights),
                                                   est::GuardConfig{});
  };
  // A network rollout after every sample is ~10x the other rows' work: four trials are enough.
  Dataset few = *ds_;
  few.trials.resize(std::min<std::size_t>(few.trials.size(), 4));
  const EvalResult a = evaluate(few, *model_, o);
  o.threads = 2;
  const EvalResult b = evaluate(few, *model_, o);
  EXPECT_EQ(results_json(a), results_json(b));
  for (const SetResult& s : a.sets) {
    double rt = 0, cv = 0, net = 0;
    for (std::size_t h = 0; h < static_cast<std::size_t>(est::kHorizon); ++h) {
      rt += (*s.runtime_mse)[h];
      cv += s.mse[3][h];
      net += s.mse[0][h];
    }
    std::printf("  %s: runtime %.4f, mlp_float %.4f x const_vel (h 1..50)\n", s.name.c_str(), rt / cv, net / cv);
    // Measured 1.036 (clean) and 1.004 (noisy) against 1.74-2.13 for the network on motion model
    // v5 (v4: 1.051 / 1.033 against 2.5-3.1): four short trials, each from a reset, where the
    // network's loss comes in bursts the guard can only answer after they began. Not the "few
    // per cent" of the long-run promise; see the guard's own tests for the sliding-window
    // bounds. The second bound says the guard removes most of the network's excess (v5: 95 %),
    // whatever the untrained network's own ratio on the fixture's data.
    EXPECT_LE(rt, 1.06 * cv) << s.name;
    EXPECT_LT(rt - cv, 0.25 * (net - cv)) << s.name;
  }
}

// The baselines' parameters are chosen on the training dyads only: a held-out test dyad, however
// different its motion, changes neither the fit nor the training rows, and the chosen values
// are points of the grids.
TEST_F(Eval, BaselineFitUsesTheTrainingDyadsOnly) {
  EvalOptions o;
  o.stride = 120;
  o.only_sets = {"train", "val_noise"};
  const EvalResult plain = evaluate(*ds_, *model_, o);
  Dataset ds = *ds_;
  TrialSamples t = ds.trials[0];
  t.dyad = 99;
  t.test = true;
  for (auto& s : t.samples)
    for (float& v : s) v = 5.0f * v + 1.0f;
  ds.trials.push_back(t);
  const EvalResult with = evaluate(ds, *model_, o);
  for (const auto& [a, b] :
       {std::pair{&plain.clean, &with.clean}, std::pair{&plain.noisy, &with.noisy}}) {
    ASSERT_TRUE(a->fit && b->fit);
    EXPECT_EQ(a->params.cv.q_psd, b->params.cv.q_psd);
    EXPECT_EQ(a->params.cv.r_var_mps2, b->params.cv.r_var_mps2);
    EXPECT_EQ(a->params.ca.q_psd, b->params.ca.q_psd);
    EXPECT_EQ(a->params.poly_degree, b->params.poly_degree);
    EXPECT_EQ(a->params.poly_span_samples, b->params.poly_span_samples);
    EXPECT_EQ(a->fit->cv.mse, b->fit->cv.mse);
  }
  EXPECT_EQ(plain.sets[0].baseline_mse, with.sets[0].baseline_mse);
  const FitOptions grids;
  const auto on = [](const std::vector<double>& g, double v) {
    return std::any_of(g.begin(), g.end(), [&](double x) { return std::abs(x - v) <= 1e-12 * x; });
  };
  for (const BaselineChoice* c : {&plain.clean, &plain.noisy}) {
    EXPECT_TRUE(on(grids.cv_q_over_r, c->params.cv.q_psd / c->params.cv.r_var_mps2));
    EXPECT_TRUE(on(grids.ca_q_over_r, c->params.ca.q_psd / c->params.ca.r_var_mps2));
    EXPECT_NE(
        std::find(grids.poly_degrees.begin(), grids.poly_degrees.end(), c->params.poly_degree),
        grids.poly_degrees.end());
    EXPECT_NE(
        std::find(grids.poly_spans.begin(), grids.poly_spans.end(), c->params.poly_span_samples),
        grids.poly_spans.end());
  }
  // Noisy inputs are measured as noisier than clean ones.
  EXPECT_GT(plain.noisy.params.cv.r_var_mps2, 100.0 * plain.clean.params.cv.r_var_mps2);
  // The fit's own door refuses test trials.
  EXPECT_THROW(training_series(ds, {ds.trials.size() - 1}, 0.0, 1), DataError);
}

// With --whole nothing is fitted: the given parameters are used and reported as such.
TEST_F(Eval, WholeModeUsesTheGivenBaselineParameters) {
  EvalOptions o;
  o.stride = 120;
  o.whole = true;
  o.whole_baselines.poly_degree = 1;
  o.whole_baselines.poly_span_samples = 20;
  const EvalResult r = evaluate(*ds_, *model_, o);
  EXPECT_FALSE(r.clean.fit.has_value());
  EXPECT_EQ(r.clean.params.poly_span_samples, 20);
  EXPECT_EQ(r.noisy.params.poly_degree, 1);
  const std::string json = results_json(r);
  EXPECT_NE(json.find("\"clean\": {\"fitted\": 0"), std::string::npos)
      << json.substr(json.find("baseline_fit"));
  EXPECT_NE(json.find("\"poly_fit\": {\"degree\": 1, \"span_samples\": 20}"), std::string::npos);
}

// The constant-acceleration row against its definition, v + a h dt, on the same windows.
TEST_F(Eval, ConstantAccelerationCurveMatchesAnIndependentComputation) {
  EvalOptions o;
  o.stride = 50;
  o.only_sets = {"val"};
  const EvalResult r = evaluate(*ds_, *model_, o);
  const Split split = split_by_dyad(*ds_, o.split_seed, 0.75);
  const auto windows = index_windows(*ds_, split.val, est::kMaxHorizon, o.stride);
  ASSERT_EQ(r.sets.at(0).windows, windows.size());
  std::array<double, est::kMaxHorizon> want{};
  for (const WindowRef& w : windows) {
    const auto& s = ds_->trials[w.trial].samples;
    const est::Sample& last = s[w.start + est::kWindow - 1];
    for (std::size_t h = 0; h < want.size(); ++h) {
      for (std::size_t c = 0; c < 3; ++c) {
        const double pred = static_cast<float>(
            static_cast<double>(last[c]) +
            static_cast<double>(last[c + 3]) * static_cast<double>(h + 1) * est::kSamplePeriodS);
        const double e = static_cast<double>(s[w.start + est::kWindow + h][c]) - pred;
        want[h] += e * e / (3.0 * static_cast<double>(windows.size()));
      }
    }
  }
  for (std::size_t h = 0; h < want.size(); ++h)
    EXPECT_NEAR(r.sets[0].baseline_mse[0][h], want[h], 1e-9 + 1e-9 * want[h]);
}

TEST_F(Eval, TraceStartsAPredictionEverySecond) {
  const PredictionTrace t = trace_predictions(ds_->trials[0], *model_, 1.0);
  ASSERT_GE(t.starts.size(), 5u);
  for (std::size_t i = 1; i < t.starts.size(); ++i) EXPECT_EQ(t.starts[i] - t.starts[i - 1], 200u);
  EXPECT_GE(t.starts[0] + 1, static_cast<std::size_t>(est::kWindow));
}

}  // namespace
}  // namespace tandem::data
