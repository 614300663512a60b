#include "abical/calibrate.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>

#include <Eigen/Dense>

#include "abical/ingest.h"
#include "abical/simulate.h"
#include "abical/status.h"
#include "estimation/fit.h"
#include "model/jacobian.h"
#include "noise/observation_noise.h"
#include "util/io_util.h"
#include "util/stats.h"
#include "util/yaml_util.h"

namespace abical {
namespace {

constexpr int kMaxFailuresKept = 5;

struct Trial {
  bool ok = false;
  std::string error;
  std::vector<ParamId> estimated;
  Eigen::VectorXd error_vec;  // estimate - truth over `estimated`
  Eigen::VectorXd sigma;      // reported
  double nees = 0.0;
};

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

Trial RunTrial(const Config& config, const NoiseOptions& sim_noise, const Scheme& scheme,
               const Calibration& truth, uint64_t seed) {
  Trial t;
  SimulationOptions so;
  so.samples_per_position = config.plan.samples_per_position;
  so.sigma = sim_noise.sigma;
  so.angle_sigma_arcsec = sim_noise.angle_sigma_arcsec;
  so.seed = seed;
  // Fitted exactly as `abical calibrate` fits a positions file (Calibrate's
  // dispatch for known orientations), without validating the config again at
  // every trial (RunMonteCarlo validated it once) and without the
  // diagnostics a trial does not read (the same estimates and covariance).
  auto r = FitWithConfig(SimulateDatasetStatistics(truth, scheme, so), config,
                         /*diagnostics=*/false);
  if (!r.ok()) {
    t.error = r.status().message();
    return t;
  }
  const int p = static_cast<int>(r->estimated.size());
  t.estimated = r->estimated;
  t.error_vec.resize(p);
  t.sigma.resize(p);
  for (int a = 0; a < p; ++a) {
    const ParamId id = r->estimated[a];
    t.error_vec[a] = r->calibration.Get(id) - truth.Get(id);
    t.sigma[a] = r->Sigma(id);
  }
  Eigen::LDLT<Eigen::MatrixXd> ldlt(r->cov_estimated);
  if (ldlt.info() != Eigen::Success) {
    t.error = "the reported covariance is not positive definite";
    return t;
  }
  t.nees = t.error_vec.dot(ldlt.solve(t.error_vec));
  t.ok = true;
  return t;
}

// sqrt(diag M^-1), M = sum_k J_k^T Sigma_k^-1 J_k at the truth, for the plan.
Eigen::VectorXd PredictedSigma(const Config& config, const Scheme& scheme, const Calibration& truth,
                               const std::vector<ParamId>& ids) {
  const std::vector<Eigen::Matrix3d> cov =
      PlannedObservationNoise(scheme.positions, truth, config.noise.sigma,
                              config.plan.samples_per_position, config.noise.angle_sigma_arcsec);
  const int p = static_cast<int>(ids.size());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(p, p);
  // The simulated times (SimulationOptions' sample rate): position k's mean
  // time about their mean, where a drift (bias_x_dt..) enters.
  const double n = static_cast<double>(scheme.positions.size());
  const double period = config.plan.samples_per_position / SimulationOptions().sample_rate_hz;
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    Position timed = scheme.positions[k];
    timed.dt_s = (static_cast<double>(k) - 0.5 * (n - 1.0)) * period;
    const ModelJacobian mj = EvaluateModelJacobian(truth, timed);
    Eigen::MatrixXd jk(3, p);
    for (int a = 0; a < p; ++a) jk.col(a) = mj.params.col(Index(ids[a]));
    m += jk.transpose() * cov[k].inverse() * jk;
  }
  return m.inverse().diagonal().cwiseMax(0.0).cwiseSqrt();
}

}  // namespace

uint64_t TrialSeed(uint64_t seed, int trial) {
  return SplitMix64(SplitMix64(seed) ^ static_cast<uint64_t>(trial));
}

bool MonteCarloSummary::AllOk() const {
  if (succeeded != trials || !nees_ok) return false;
  for (const auto& p : params)
    if (!p.sigma_ok || !p.bias_ok) return false;
  return true;
}

Expected<MonteCarloSummary> RunMonteCarlo(const Config& config, const Calibration& truth,
                                          const MonteCarloOptions& options) {
  if (options.trials < 2) return InvalidInput("montecarlo: --trials must be >= 2");
  if (options.trials > limits::kMaxTrials || options.threads > limits::kMaxThreads) {
    return InvalidInput("montecarlo: at most " + std::to_string(limits::kMaxTrials) +
                        " trials and " + std::to_string(limits::kMaxThreads) + " threads");
  }
  if (Status s = config.Validate(); !s.ok()) return s;
  auto scheme = ResolveScheme(config.plan.scheme, config.plan.tilt_deg);
  if (!scheme.ok()) return scheme.status();
  // A trial's cost does not grow with the samples per position (it draws
  // each position's statistics, SimulateDatasetStatistics): the trial count
  // alone bounds the run.
  const NoiseOptions sim_noise = options.simulation_noise.value_or(config.noise);
  const int n = options.trials;
  std::vector<Trial> trials(n);
  std::atomic<int> next{0};
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) {
      trials[i] = RunTrial(config, sim_noise, *scheme, truth, TrialSeed(options.seed, i));
      const int d = ++done;
      if (options.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        options.progress(d, n);
      }
    }
  };
  int threads =
      options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, n);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();

  // Aggregate in trial order: the same sums for any number of threads.
  MonteCarloSummary s;
  s.trials = n;
  s.seed = options.seed;
  s.scheme = scheme->name;
  s.model = config.model.type;
  const Trial* first = nullptr;
  for (const Trial& t : trials) {
    if (t.ok) {
      if (first == nullptr) first = &t;
      if (t.estimated != first->estimated) {
        return Status(StatusCode::kCheckFailed,
                      "montecarlo: the trials estimated different parameter sets (the "
                      "observability check depends on the noise): cannot aggregate");
      }
      ++s.succeeded;
    } else if (static_cast<int>(s.failures.size()) < kMaxFailuresKept) {
      s.failures.push_back(t.error);
    }
  }
  if (s.succeeded < 2) {
    return Status(StatusCode::kCheckFailed,
                  "montecarlo: fewer than 2 trials succeeded" +
                      (s.failures.empty() ? std::string() : ": " + s.failures.front()));
  }
  const std::vector<ParamId>& ids = first->estimated;
  const int p = static_cast<int>(ids.size());
  const double m = s.succeeded;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(p), sum_sigma = Eigen::VectorXd::Zero(p);
  double sum_nees = 0.0;
  for (const Trial& t : trials) {
    if (!t.ok) continue;
    sum += t.error_vec;
    sum_sigma += t.sigma;
    sum_nees += t.nees;
  }
  const Eigen::VectorXd mean = sum / m;
  Eigen::VectorXd ss = Eigen::VectorXd::Zero(p);
  for (const Trial& t : trials)
    if (t.ok) ss += (t.error_vec - mean).cwiseAbs2();
  const Eigen::VectorXd empirical = (ss / (m - 1.0)).cwiseSqrt();
  const Eigen::VectorXd predicted = PredictedSigma(config, *scheme, truth, ids);
  // The sample standard deviation of m normal draws has relative standard
  // error 1 / sqrt(2 (m - 1)).
  s.sigma_ratio_tolerance = options.sigma_tolerance_k / std::sqrt(2.0 * (m - 1.0));
  for (int a = 0; a < p; ++a) {
    MonteCarloParam q;
    q.id = ids[a];
    q.truth = truth.Get(ids[a]);
    q.mean_error = mean[a];
    q.empirical_sigma = empirical[a];
    q.reported_sigma = sum_sigma[a] / m;
    q.predicted_sigma = predicted[a];
    q.mean_error_z = empirical[a] > 0.0 ? mean[a] / (empirical[a] / std::sqrt(m)) : 0.0;
    q.ratio_empirical_reported =
        q.reported_sigma > 0.0 ? q.empirical_sigma / q.reported_sigma : 0.0;
    q.ratio_reported_predicted =
        q.predicted_sigma > 0.0 ? q.reported_sigma / q.predicted_sigma : 0.0;
    q.sigma_ok = std::abs(q.ratio_empirical_reported - 1.0) <= s.sigma_ratio_tolerance;
    q.bias_ok = std::abs(q.mean_error_z) <= options.sigma_tolerance_k;
    s.params.push_back(q);
  }
  s.nees_dof = p;
  s.mean_nees = sum_nees / m;
  const double dof = m * p;
  s.nees_low = Chi2Quantile(options.alpha / 2.0, dof) / m;
  s.nees_high = Chi2Quantile(1.0 - options.alpha / 2.0, dof) / m;
  s.nees_ok = s.mean_nees >= s.nees_low && s.mean_nees <= s.nees_high;
  return s;
}

std::string MonteCarloToYaml(const MonteCarloSummary& s) {
  std::string o = "abical_montecarlo: 1\n";
  o += "scheme: " + QuoteYamlString(s.scheme) + "\n";
  o += "model: " + s.model + "\n";
  o += "seed: " + std::to_string(s.seed) + "\n";
  o += "trials: " + std::to_string(s.trials) + "\n";
  o += "succeeded: " + std::to_string(s.succeeded) + "\n";
  o += "failures:";
  o += s.failures.empty() ? " []\n" : "\n";
  for (const auto& f : s.failures) o += "  - " + QuoteYamlString(f) + "\n";
  o += "sigma_ratio_tolerance: " + FormatDouble(s.sigma_ratio_tolerance) +
       "   # allowed |empirical/reported - 1|\n";
  o += "parameters:\n";
  for (const auto& q : s.params) {
    o += std::string("  ") + ParamName(q.id) + ": {truth: " + FormatDouble(q.truth) +
         ", mean_error: " + FormatDouble(q.mean_error) +
         ", mean_error_z: " + FormatDouble(q.mean_error_z) +
         ", empirical_sigma: " + FormatDouble(q.empirical_sigma) +
         ", reported_sigma: " + FormatDouble(q.reported_sigma) +
         ", predicted_sigma: " + FormatDouble(q.predicted_sigma) +
         ", empirical_over_reported: " + FormatDouble(q.ratio_empirical_reported) +
         ", reported_over_predicted: " + FormatDouble(q.ratio_reported_predicted) +
         ", sigma_ok: " + (q.sigma_ok ? "true" : "false") +
         ", bias_ok: " + (q.bias_ok ? "true" : "false") + "}\n";
  }
  o += "nees:\n";
  o += "  mean: " + FormatDouble(s.mean_nees) + "\n";
  o += "  dof: " + std::to_string(s.nees_dof) + "\n";
  o += "  interval: [" + FormatDouble(s.nees_low) + ", " + FormatDouble(s.nees_high) + "]\n";
  o += std::string("  ok: ") + (s.nees_ok ? "true" : "false") + "\n";
  o += std::string("ok: ") + (s.AllOk() ? "true" : "false") + "\n";
  return o;
}

std::string FormatMonteCarlo(const MonteCarloSummary& s) {
  std::string o;
  char line[320];
  std::snprintf(line, sizeof(line),
                "abical montecarlo: %d/%d trials fitted (%s model, scheme %s, seed %llu)\n",
                s.succeeded, s.trials, s.model.c_str(), s.scheme.c_str(),
                static_cast<unsigned long long>(s.seed));
  o += line;
  std::snprintf(line, sizeof(line), "%-16s %12s %7s %12s %12s %12s %8s %8s  %s\n", "parameter",
                "mean error", "z", "empirical", "reported", "predicted", "emp/rep", "rep/pred",
                "check");
  o += line;
  for (const auto& q : s.params) {
    std::snprintf(line, sizeof(line), "%-16s %12.4g %7.2f %12.4g %12.4g %12.4g %8.3f %8.3f  %s\n",
                  ParamName(q.id), q.mean_error, q.mean_error_z, q.empirical_sigma,
                  q.reported_sigma, q.predicted_sigma, q.ratio_empirical_reported,
                  q.ratio_reported_predicted,
                  q.sigma_ok && q.bias_ok ? "ok" : (!q.sigma_ok ? "SIGMA" : "BIAS"));
    o += line;
  }
  std::snprintf(line, sizeof(line),
                "sigma ratio tolerance: |emp/rep - 1| <= %.3f\n"
                "mean NEES %.3f for %d parameters, acceptance interval [%.3f, %.3f]: %s\n",
                s.sigma_ratio_tolerance, s.mean_nees, s.nees_dof, s.nees_low, s.nees_high,
                s.nees_ok ? "ok" : "OUTSIDE");
  o += line;
  for (const auto& f : s.failures) o += "failed trial: " + f + "\n";
  o += s.AllOk() ? "the reported covariance agrees with the Monte Carlo\n"
                 : "CHECK FAILED: the reported covariance disagrees with the Monte Carlo\n";
  return o;
}

namespace {

// One parameter's map of MonteCarloToYaml.
Status ReadMonteCarloParam(const std::string& name, const YAML::Node& n, const std::string& source,
                           MonteCarloParam* q) {
  auto id = ParamIdFromName(name);
  if (!id) {
    return InvalidInput(yaml::Where(source, n) + ": unknown parameter '" + name +
                        "' (the names of docs/model.md)");
  }
  if (!n.IsMap()) return InvalidInput(yaml::Where(source, n) + ": " + name + " must be a map");
  q->id = *id;
  struct Field {
    const char* key;
    double* value;
  };
  const Field fields[] = {{"truth", &q->truth},
                          {"mean_error", &q->mean_error},
                          {"mean_error_z", &q->mean_error_z},
                          {"empirical_sigma", &q->empirical_sigma},
                          {"reported_sigma", &q->reported_sigma},
                          {"predicted_sigma", &q->predicted_sigma},
                          {"empirical_over_reported", &q->ratio_empirical_reported},
                          {"reported_over_predicted", &q->ratio_reported_predicted}};
  for (const Field& f : fields) {
    if (!n[f.key]) {
      return InvalidInput(yaml::Where(source, n) + ": " + name + " has no '" + f.key + "'");
    }
    *f.value = n[f.key].as<double>();
  }
  q->sigma_ok = n["sigma_ok"].as<bool>();
  q->bias_ok = n["bias_ok"].as<bool>();
  return Status::Ok();
}

}  // namespace

Expected<MonteCarloSummary> ParseMonteCarloYaml(const std::string& text,
                                                const std::string& source) {
  auto doc = yaml::Load(text, source);
  if (!doc.ok()) return doc.status();
  if (!doc->IsMap() || !(*doc)["abical_montecarlo"]) {
    return InvalidInput(source +
                        ": not an abical montecarlo file (no 'abical_montecarlo' key; write one "
                        "with abical montecarlo CONFIG TRUTH -o MC.yaml)");
  }
  const YAML::Node& d = *doc;
  MonteCarloSummary s;
  try {
    for (const char* key : {"trials", "succeeded", "parameters", "nees"}) {
      if (!d[key]) return InvalidInput(source + ": the montecarlo file has no '" + key + "'");
    }
    s.trials = d["trials"].as<int>();
    s.succeeded = d["succeeded"].as<int>();
    if (d["seed"]) s.seed = d["seed"].as<uint64_t>();
    if (d["scheme"]) s.scheme = d["scheme"].as<std::string>();
    if (d["model"]) s.model = d["model"].as<std::string>();
    if (d["sigma_ratio_tolerance"])
      s.sigma_ratio_tolerance = d["sigma_ratio_tolerance"].as<double>();
    if (d["failures"] && d["failures"].IsSequence())
      for (const auto& f : d["failures"]) s.failures.push_back(f.as<std::string>());
    if (!d["parameters"].IsMap()) {
      return InvalidInput(yaml::Where(source, d["parameters"]) + ": parameters must be a map");
    }
    for (const auto& kv : d["parameters"]) {
      MonteCarloParam q;
      if (Status st = ReadMonteCarloParam(kv.first.as<std::string>(), kv.second, source, &q);
          !st.ok())
        return st;
      s.params.push_back(q);
    }
    const YAML::Node nees = d["nees"];
    s.mean_nees = nees["mean"].as<double>();
    s.nees_dof = nees["dof"].as<int>();
    if (!nees["interval"].IsSequence() || nees["interval"].size() != 2) {
      return InvalidInput(yaml::Where(source, nees) + ": nees.interval must be [low, high]");
    }
    s.nees_low = nees["interval"][0].as<double>();
    s.nees_high = nees["interval"][1].as<double>();
    s.nees_ok = nees["ok"].as<bool>();
  } catch (const YAML::Exception& e) {
    return InvalidInput(source + ":" + std::to_string(e.mark.line + 1) +
                        ": montecarlo file: a value of the wrong type or shape: " + e.msg);
  }
  if (s.trials < 2 || s.succeeded < 0 || s.succeeded > s.trials) {
    return InvalidInput(source + ": trials " + std::to_string(s.trials) + ", succeeded " +
                        std::to_string(s.succeeded) + ": not a Monte Carlo run");
  }
  std::sort(s.params.begin(), s.params.end(),
            [](const MonteCarloParam& a, const MonteCarloParam& b) { return a.id < b.id; });
  return s;
}

Expected<MonteCarloSummary> LoadMonteCarloFile(const std::string& path) {
  auto text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseMonteCarloYaml(*text, path);
}

}  // namespace abical
