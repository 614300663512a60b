// Shared by the registry tests: synthetic results with known values and
// sigmas (written by the library's own writer), and the PostgreSQL test
// server of the ctest fixture (tests/pg_cluster.sh).
#ifndef ABICAL_TESTS_REGISTRY_FIXTURE_H_
#define ABICAL_TESTS_REGISTRY_FIXTURE_H_

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>

#include <Eigen/LU>
#include <string>
#include <thread>

#include "abical/model.h"
#include "abical/result.h"
#include "registry/backend.h"
#include "util/sha256.h"

namespace abical::test {

// A linear-model result of the 12 triad parameters at `values` (file units;
// the rest from QuartzFlex-like defaults) with a diagonal covariance of
// `sigmas`, calibrated at `run_utc`, of unit `serial` ("" for none).
inline std::string SyntheticResult(const std::string& serial, const std::string& run_utc,
                                   const Calibration& values,
                                   const std::map<ParamId, double>& sigmas) {
  CalibrationResult r;
  r.model = "linear";
  r.calibration = values;
  r.K = KFromCalibration(values);  // the blocks the reader checks against the parameters
  r.K_inv = r.K.inverse();
  r.output_unit = "mA";
  r.nominal_scale = 1.25;
  for (ParamId id : TriadLinearParams()) r.estimated.push_back(id);
  const int n = static_cast<int>(r.estimated.size());
  r.cov_estimated = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    const auto s = sigmas.find(r.estimated[i]);
    const double sigma = s != sigmas.end() ? s->second : 1e-6;
    r.cov_estimated(i, i) = sigma * sigma;
  }
  r.cov_predicted = r.cov_estimated;
  r.fit.positions = 8;
  r.fit.samples = 8000;
  r.fit.dof = 12;
  r.fit.chi2 = 11.0;
  r.fit.p_value = 0.53;
  r.fit.sigma_source = "scatter";
  r.provenance.present = !run_utc.empty();
  r.provenance.abical_version = "test";
  r.provenance.run_utc = run_utc;
  r.provenance.command_line = "synthetic";
  r.provenance.inputs.push_back({"data", "synthetic.csv", 100, Sha256Hex(serial + run_utc)});
  r.provenance.unit.serial = serial;
  return ResultToYaml(r);
}

// The PostgreSQL test server's folder (ctest's ENVIRONMENT), or "" with why not.
inline std::string PgSocketDir(std::string* why) {
  const char* dir = std::getenv("ABICAL_TEST_PG_DIR");
  if (dir == nullptr || *dir == '\0') {
    *why =
        "ABICAL_TEST_PG_DIR is not set (run the test through ctest, whose pg_cluster fixture "
        "starts the server)";
    return "";
  }
  std::ifstream f(std::string(dir) + "/status");
  std::string status;
  std::getline(f, status);
  if (status != "running") {
    *why = "no PostgreSQL test server: " +
           (status.empty() ? "no " + std::string(dir) + "/status" : status);
    return "";
  }
  std::ifstream sock(std::string(dir) + "/socket");
  std::string path;
  std::getline(sock, path);
  if (path.empty()) *why = "no " + std::string(dir) + "/socket";
  return path;
}

// A fresh, empty database `name` on the test server; its URL, or "" with why not.
inline std::string FreshPgDatabase(const std::string& name, std::string* why) {
  const std::string sock = PgSocketDir(why);
  if (sock.empty()) return "";
  auto admin = registry::OpenPostgres("postgresql:///postgres?host=" + sock + "&user=postgres");
  if (!admin.ok()) {
    *why = admin.status().message();
    return "";
  }
  // `name` is a test's own constant; CREATE DATABASE takes no parameters.
  Status s;
  for (int attempt = 0; attempt < 20; ++attempt) {
    (void)(*admin)->Exec("DROP DATABASE IF EXISTS " + name + " WITH (FORCE)");
    s = (*admin)->Exec("CREATE DATABASE " + name);
    if (s.ok()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (!s.ok()) {
    *why = s.message();
    return "";
  }
  return "postgresql:///" + name + "?host=" + sock + "&user=postgres";
}

}  // namespace abical::test

#endif  // ABICAL_TESTS_REGISTRY_FIXTURE_H_
