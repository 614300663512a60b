// The linear bias drift in time (bias_x_dt, bias_y_dt, bias_z_dt; docs/model.md,
// docs/design.md "Position order and a linear bias drift"): recovery by the
// full fit over 20 seeds against the sigma it reports; the bias the fit
// without the drift takes, against the alias design predicts; an order of the
// eight positions whose alias is zero to rounding; the refusals (no time,
// drift unobservable, a model that cannot fit it); the result file's keys.
// Synthetic truths, fixed seeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "abical/config.h"
#include "abical/design.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "test_support.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical {
namespace {

// "Within 4 sigma": the usual bound of a noisy estimate against its sigma.
constexpr double kWithinSigmas = 4.0;
// Probability that a correct sigma is rejected by the spread check (per
// parameter), as in table_errors_test.cc.
constexpr double kSpreadFalseAlarm = 1e-4;
constexpr int kSeeds = 20;
// 100 samples at 1 Hz: 100 s per position, an 800 s run of the eight.
constexpr int kSamples = 100;
constexpr double kRateHz = 1.0;
constexpr double kSigma = 1e-5;  // output units (mA): 8 ug per sample

// A warm-up drift of a few hundredths of a ug/s: 15-30 ug over the run, a
// few ug within one dwell (below the per-sample noise of 8 ug).
Calibration DriftingTruth() {
  Calibration c = test::QuartzFlexTruth();
  c.drift = {0.05e-6, -0.025e-6, 0.04e-6};  // mA/s at ~1.25 mA/g: 0.04, -0.02, 0.032 ug/s
  return c;
}

SimulationOptions Options(uint64_t seed) {
  SimulationOptions o;
  o.samples_per_position = kSamples;
  o.sigma = kSigma;
  o.sample_rate_hz = kRateHz;
  o.seed = seed;
  return o;
}

FullFitOptions FitOptions(bool drift) {
  FullFitOptions o;
  o.drift = drift;
  o.noise.misfit = "none";  // the no-drift fit rejects by chi2: report, do not model it
  o.output_unit = "mA";
  o.nominal_scale = 1.25;
  return o;
}

DesignModel PlanModel() {
  DesignModel m;
  m.sigma = kSigma;
  m.samples = kSamples;
  m.nominal_scale = 1.25;
  return m;
}

RunTiming PlanTiming() { return {kSamples / kRateHz, 0.0}; }

std::vector<ParamId> FifteenParams() {
  std::vector<ParamId> ids(TriadLinearParams().begin(), TriadLinearParams().end());
  for (ParamId id : DriftParams()) ids.push_back(id);
  return ids;
}

// The eight's usual order (the paper's): every parameter within its sigma
// with the drift estimated (20 seeds: |z| < 4, sum of z^2 a chi-square of 20
// dof), and the fit without the drift biased by the alias design predicts
// (the 20-seed mean bias within 3 sigma of the mean, plus 2 % of the alias).
TEST(Drift, RecoveredOverTwentySeedsAndAliasMatchesDesign) {
  const Calibration truth = DriftingTruth();
  const Scheme eight = EightPositionScheme();
  const std::vector<ParamId> ids = FifteenParams();
  std::vector<double> sum_z2(ids.size(), 0.0), max_z(ids.size(), 0.0);
  std::vector<double> bias_sum(kNumTriadLinear, 0.0), sigma_no_drift(kNumTriadLinear, 0.0);
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const Dataset data = SimulateDataset(truth, eight, Options(seed));
    auto with = FitFull(data, FitOptions(true));
    ASSERT_TRUE(with.ok()) << with.status().message();
    ASSERT_EQ(with->estimated, ids);
    EXPECT_NEAR(with->drift_t_ref_s, 0.5 * (8 * kSamples - 1) / kRateHz, 1e-9);
    for (size_t c = 0; c < ids.size(); ++c) {
      const double z = (with->calibration.Get(ids[c]) - truth.Get(ids[c])) / with->Sigma(ids[c]);
      sum_z2[c] += z * z;
      max_z[c] = std::max(max_z[c], std::abs(z));
    }
    auto without = FitFull(data, FitOptions(false));
    ASSERT_TRUE(without.ok()) << without.status().message();
    for (int c = 0; c < kNumTriadLinear; ++c) {
      const ParamId id = ParamFromIndex(c);
      bias_sum[c] += without->calibration.Get(id) - truth.Get(id);
      sigma_no_drift[c] = with->Sigma(id);  // the noise's sigma of one fit
    }
  }
  const double lo = Chi2Quantile(kSpreadFalseAlarm / 2, kSeeds);
  const double hi = Chi2Quantile(1 - kSpreadFalseAlarm / 2, kSeeds);
  for (size_t c = 0; c < ids.size(); ++c) {
    EXPECT_LT(max_z[c], kWithinSigmas) << ParamName(ids[c]);
    EXPECT_GT(sum_z2[c], lo) << ParamName(ids[c]);
    EXPECT_LT(sum_z2[c], hi) << ParamName(ids[c]);
  }

  // The alias per 1 ug/s, in people's units, times the truth's drift in ug/s.
  auto alias = AnalyzeDriftAlias(TimedPositions(eight.positions, PlanTiming()), PlanModel());
  ASSERT_TRUE(alias.ok()) << alias.status().message();
  double largest = 0.0;
  for (int c = 0; c < kNumTriadLinear; ++c) {
    const ParamId id = ParamFromIndex(c);
    double predicted = 0.0;  // file units
    for (int a = 0; a < 3; ++a) {
      const double drift_ug_s = truth.drift[a] * PeopleFactor(pid::kBiasXDt, 1.25);
      predicted += alias->bias_people[a][c] * drift_ug_s / PeopleFactor(id, 1.25);
    }
    const double mean_bias = bias_sum[c] / kSeeds;
    const double tol = 3.0 * sigma_no_drift[c] / std::sqrt(kSeeds) + 0.02 * std::abs(predicted);
    EXPECT_NEAR(mean_bias, predicted, tol) << ParamName(id);
    largest = std::max(largest, std::abs(predicted) / sigma_no_drift[c]);
  }
  // The check means something: the drift biases the usual order by many sigma.
  EXPECT_GT(largest, 10.0);
}

// Every order of the eight: the best has an alias of zero to rounding (1e-12
// of the usual order's), its drift is estimated at no cost in sigma, and the
// fit without the drift in that order is unbiased where the usual order's is not.
TEST(Drift, EightHasAnOrderInsensitiveToDrift) {
  const Scheme eight = EightPositionScheme();
  auto ord = OrderForDrift(eight, {60.0, 10.0}, DesignModel());
  ASSERT_TRUE(ord.ok()) << ord.status().message();
  EXPECT_TRUE(ord->exhaustive);
  EXPECT_EQ(ord->orders_tried, 40320);
  EXPECT_GT(ord->given.max_abs, 1.0);
  EXPECT_LE(ord->proposed.max_abs, 1e-12 * ord->given.max_abs);
  ASSERT_EQ(ord->scheme.positions.size(), 8u);
  EXPECT_EQ(DistinctPositions(ord->scheme), 8);

  // sigma with the drift free: unchanged (to rounding) in the proposed order.
  DesignModel with;
  with.drift = true;
  const RunTiming timing{60.0, 10.0};
  auto a0 = AnalyzeDesign(TimedPositions(ord->scheme.positions, timing), DesignModel());
  auto a1 = AnalyzeDesign(TimedPositions(ord->scheme.positions, timing), with);
  ASSERT_TRUE(a0.ok() && a1.ok());
  ASSERT_EQ(a1->sigma.size(), 15u);
  for (int c = 0; c < kNumTriadLinear; ++c)
    EXPECT_NEAR(a1->sigma[c].sigma / a0->sigma[c].sigma, 1.0, 1e-9) << ParamName(a0->free[c]);

  const Calibration truth = DriftingTruth();
  const Scheme proposed = OrderForDrift(eight, PlanTiming(), PlanModel())->scheme;
  auto usual = FitFull(SimulateDataset(truth, eight, Options(7)), FitOptions(false));
  auto best = FitFull(SimulateDataset(truth, proposed, Options(7)), FitOptions(false));
  ASSERT_TRUE(usual.ok() && best.ok());
  double usual_max = 0.0;
  for (ParamId id : TriadLinearParams()) {
    const double z_best = (best->calibration.Get(id) - truth.Get(id)) / best->Sigma(id);
    EXPECT_LT(std::abs(z_best), kWithinSigmas) << ParamName(id);
    usual_max = std::max(usual_max,
                         std::abs(usual->calibration.Get(id) - truth.Get(id)) / usual->Sigma(id));
  }
  EXPECT_GT(usual_max, 10.0);
}

// Without a time, or with every position at one time, the drift cannot be fitted.
TEST(Drift, RefusedWithoutTimesAndWhenUnobservable) {
  Dataset data = SimulateDataset(DriftingTruth(), EightPositionScheme(), Options(3));
  data.source = "run.csv";
  Dataset no_time = data;
  for (PositionData& p : no_time.positions) p.time_first_s = p.time_last_s = NAN;
  auto r = FitFull(no_time, FitOptions(true));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(r.status().message().find("run.csv"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("time_s"), std::string::npos) << r.status().message();

  Dataset one_time = data;
  for (PositionData& p : one_time.positions) p.time_first_s = p.time_last_s = 5.0;
  auto u = FitFull(one_time, FitOptions(true));
  ASSERT_FALSE(u.ok());
  EXPECT_EQ(u.status().code(), StatusCode::kUnobservable);
  EXPECT_NE(u.status().message().find("bias_x_dt cannot be estimated"), std::string::npos)
      << u.status().message();
  FullFitOptions hold = FitOptions(true);
  hold.hold_unobservable = true;
  auto h = FitFull(one_time, hold);
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_EQ(h->estimated.size(), static_cast<size_t>(kNumTriadLinear));
  for (ParamId id : DriftParams()) {
    EXPECT_NE(std::find(h->held_unobservable.begin(), h->held_unobservable.end(), id),
              h->held_unobservable.end());
  }

  for (const char* bad :
       {"model:\n  type: linear\n  drift: bias\n",
        "model:\n  drift: bias\nthermal:\n  orders: {bias: 1}\n", "model:\n  drift: quadratic\n"}) {
    auto c = ParseConfigYaml(bad, "c.yaml");
    const Status s = c.ok() ? c->Validate() : c.status();
    EXPECT_FALSE(s.ok()) << bad;
    EXPECT_NE(s.message().find("drift"), std::string::npos) << s.message();
  }
}

// The result file carries the drift's parameters and its reference time,
// read back exactly (YAML and JSON).
TEST(Drift, ResultRoundTrip) {
  const Dataset data = SimulateDataset(DriftingTruth(), EightPositionScheme(), Options(5));
  auto r = FitFull(data, FitOptions(true));
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::string yaml = ResultToYaml(*r);
  EXPECT_NE(yaml.find("  bias_z_dt: {value: "), std::string::npos);
  EXPECT_NE(yaml.find("drift: {model: bias, t_ref_s: 399.5}"), std::string::npos);
  auto back = ParseResultYaml(yaml, "r.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->drift_t_ref_s, r->drift_t_ref_s);
  EXPECT_EQ(back->estimated, r->estimated);
  for (ParamId id : DriftParams()) {
    EXPECT_EQ(back->calibration.Get(id), r->calibration.Get(id));
    EXPECT_EQ(back->Sigma(id), r->Sigma(id));
  }
  EXPECT_EQ(ResultToYaml(*back), yaml);
  auto json = YamlToJson(yaml, "r.yaml");
  ASSERT_TRUE(json.ok());
  EXPECT_NE(json->find("\"t_ref_s\""), std::string::npos);
  EXPECT_FALSE(ParseResultYaml(yaml.substr(0, yaml.find("drift: {")) + "drift: {model: bias}\n" +
                                   yaml.substr(yaml.find("\n", yaml.find("drift: {")) + 1),
                               "bad.yaml")
                   .ok());
}

// The CLI: design --order-for-drift writes a scheme in that order; calibrate
// --drift bias refuses a file without time_s (exit 2).
TEST(Drift, Cli) {
  test::TempDir dir;
  const std::string out = dir.File("order.yaml");
  auto d = test::RunCli(
      "design --scheme eight --dwell-s 60 --move-s 10 --drift bias "
      "--order-for-drift -o " +
      out);
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_NE(d.out.find("drift alias, proposed order"), std::string::npos);
  auto s = LoadSchemeFile(out);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->positions.size(), 8u);
  EXPECT_EQ(test::RunCli("design --scheme eight --order-for-drift").exit_code, 2);

  const std::string csv = dir.File("no_time.csv");
  std::string text = "position,tilt_deg,rotary_deg,vx,vy,vz\n";
  const Scheme eight = EightPositionScheme();
  const Calibration truth = test::QuartzFlexTruth();
  for (size_t k = 0; k < eight.positions.size(); ++k) {
    const Eigen::Vector3d v =
        PredictOutput(truth, eight.positions[k].tilt_deg, eight.positions[k].rotary_deg);
    for (int j = 0; j < 3; ++j) {
      text += std::to_string(k + 1) + "," + FormatDouble(eight.positions[k].tilt_deg) + "," +
              FormatDouble(eight.positions[k].rotary_deg) + "," +
              FormatDouble(v[0] + 1e-5 * (j - 1)) + "," + FormatDouble(v[1] - 1e-5 * (j - 1)) +
              "," + FormatDouble(v[2] + 2e-5 * (j % 2)) + "\n";
    }
  }
  test::WriteText(csv, text);
  auto c = test::RunCli("calibrate " + test::SourceDir() + "/configs/eight_position.yaml " + csv +
                        " --drift bias");
  EXPECT_EQ(c.exit_code, 2) << c.out << c.err;
  EXPECT_NE(c.err.find("time_s"), std::string::npos) << c.err;
}

// A continuous log (static detection; the intervals' times): the drift the
// simulator puts in is recovered within its sigma.
TEST(Drift, ContinuousLogThroughStaticDetection) {
  test::TempDir dir;
  test::WriteText(dir.File("truth.yaml"), TruthToYaml(DriftingTruth()));
  test::WriteText(dir.File("c.yaml"), "sensor:\n  output_unit: mA\n  nominal_scale: 1.25\n");
  auto s = test::RunCli("simulate --truth " + dir.File("truth.yaml") +
                        " --scheme eight --samples 100 --rate 10 --sigma 1e-5 --seed 2 "
                        "--continuous --dwell 30 -o " +
                        dir.File("log.csv"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  auto c = test::RunCli("calibrate " + dir.File("c.yaml") + " " + dir.File("log.csv") +
                        " --scheme eight --drift bias -o " + dir.File("r.yaml"));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  auto r = LoadResultFile(dir.File("r.yaml"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Calibration truth = DriftingTruth();
  for (ParamId id : DriftParams()) {
    const double z = (r->calibration.Get(id) - truth.Get(id)) / r->Sigma(id);
    EXPECT_LT(std::abs(z), kWithinSigmas) << ParamName(id);
  }
  EXPECT_GT(r->calibration.Get(pid::kBiasXDt) / r->Sigma(pid::kBiasXDt), 5.0);  // seen
}

}  // namespace
}  // namespace abical
