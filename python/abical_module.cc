// abical._abical: the library for Python (pybind11). Thin: every call goes
// through the same library functions as the CLI, and a result travels as its
// result-file text, so that Python sees exactly the numbers the CLI writes.
// The Python package (python/abical/__init__.py) builds the user's API on it.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>

#include "abical/abical.h"
#include "ingest/csv_text.h"
#include "util/io_util.h"

namespace py = pybind11;

namespace abical {
namespace {

// Raised as abical.Error, with the library's message (file:line: what).
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A message names files as given: bytes that are not UTF-8 as \xNN (the
// names policy, EscapeNonUtf8), so that Python gets an abical.Error, not a
// UnicodeDecodeError while raising it.
template <typename T>
T Value(Expected<T> e) {
  if (!e.ok()) throw Error(EscapeNonUtf8(e.status().message()));
  return std::move(*e);
}

void Check(const Status& s) {
  if (!s.ok()) throw Error(EscapeNonUtf8(s.message()));
}

// A config from a path, or from YAML text (a dict arrives as JSON, which is YAML).
Config LoadConfig(const std::string& config, bool is_path) {
  Config c = Value(is_path ? LoadConfigFile(config) : ParseConfigYaml(config, "<config>"));
  Check(c.Validate());
  return c;
}

// The result file text of `abical calibrate CONFIG DATA -o RESULT`, with the
// GIL released (the caller's call_guard) for the fit.
std::string CalibrateText(const std::string& config, bool config_is_path,
                          const std::string& data_path) {
  const Config c = LoadConfig(config, config_is_path);
  const Observations obs = Value(LoadObservations(data_path, c.ingest));
  const CalibrationResult r = Value(Calibrate(obs, c));
  return ResultFileText(r, obs);
}

CalibrationResult ParseResult(const std::string& text, const std::string& source) {
  CalibrationResult r = Value(ParseResultYaml(text, source));
  Check(ValidateResult(r, source));
  return r;
}

// The design file of `abical design CONFIG --format yaml` for a model without
// the optimiser's reference (the 12-parameter linear model's reference is closed form).
std::string DesignText(const std::string& config, bool config_is_path) {
  const Config c = LoadConfig(config, config_is_path);
  DesignModel m;
  m.turntable = c.model.turntable;
  m.nonlinearity = c.model.nonlinearity;
  m.sigma = c.noise.sigma;
  m.samples = c.plan.samples_per_position;
  m.angle_sigma_arcsec = c.noise.angle_sigma_arcsec;
  m.nominal_scale = c.sensor.nominal_scale;
  Check(m.Validate());
  const Scheme scheme = Value(ResolveScheme(c.plan.scheme, c.plan.tilt_deg));
  const DesignAnalysis a = Value(AnalyzeDesign(scheme.positions, m));
  return SchemeToYaml(scheme, "design:\n" + DesignAnalysisYaml(a, m, 2));
}

// The CSV of `abical simulate CONFIG --truth TRUTH --seed S` (positions).
std::string SimulateText(const std::string& config, bool config_is_path, const std::string& truth,
                         bool truth_is_path, uint64_t seed, std::optional<long long> samples,
                         std::optional<double> sigma) {
  const Config c = config.empty() ? Config() : LoadConfig(config, config_is_path);
  const Calibration t =
      Value(truth_is_path ? LoadTruthFile(truth) : ParseTruthYaml(truth, "<truth>"));
  const Scheme scheme = Value(ResolveScheme(c.plan.scheme, c.plan.tilt_deg));
  Check(CheckCalibrationScheme(scheme, c.plan.scheme));
  SimulationOptions o;
  // Left out (None): the config's; given: checked as the CLI checks its flags.
  const long long n = samples.value_or(c.plan.samples_per_position);
  o.samples_per_position = static_cast<int>(
      std::clamp<long long>(n, -1, static_cast<long long>(limits::kMaxSamplesPerPosition) + 1));
  o.sigma = sigma.value_or(c.noise.sigma);
  o.angle_sigma_arcsec = c.noise.angle_sigma_arcsec;
  o.seed = seed;
  Check(o.Validate());
  if (static_cast<double>(o.samples_per_position) * scheme.positions.size() >
      limits::kMaxSimulatedRows) {
    throw Error("samples x positions is beyond the limit of simulated rows");
  }
  return SimulateCsv(t, scheme, o);
}

// Readings (N x 3, output units) through a result: specific force (g), its
// sigma, inclination and toolface (deg) with their sigma.
py::dict Apply(const std::string& result_text, const Eigen::MatrixXd& v,
               const Eigen::Vector3d& row_sigma) {
  if (v.cols() != 3) throw Error("apply: readings must be N x 3 (vx, vy, vz)");
  const CalibrationResult r = ParseResult(result_text, "<result>");
  const Eigen::Vector3d s = Value(ResolveRowSigma(r, row_sigma));
  const Eigen::Matrix3d cov = s.cwiseProduct(s).asDiagonal();
  Eigen::MatrixXd f(v.rows(), 3), fs(v.rows(), 3);
  Eigen::VectorXd inc(v.rows()), inc_s(v.rows()), tf(v.rows()), tf_s(v.rows());
  for (Eigen::Index i = 0; i < v.rows(); ++i) {
    const AppliedReading a = ApplyCalibration(r, v.row(i).transpose(), cov);
    f.row(i) = a.f_g.transpose();
    fs.row(i) = a.f_sigma.transpose();
    inc(i) = a.inclination_deg;
    inc_s(i) = a.inclination_sigma_deg;
    tf(i) = a.toolface_deg;
    tf_s(i) = a.toolface_sigma_deg;
  }
  py::dict d;
  d["f_g"] = f;
  d["f_sigma_g"] = fs;
  d["inclination_deg"] = inc;
  d["inclination_sigma_deg"] = inc_s;
  d["toolface_deg"] = tf;
  d["toolface_sigma_deg"] = tf_s;
  return d;
}

// The drift YAML of `abical compare OLD NEW`.
std::string CompareText(const std::string& old_text, const std::string& new_text,
                        double z_threshold) {
  const CalibrationResult a = ParseResult(old_text, "<old>");
  const CalibrationResult b = ParseResult(new_text, "<new>");
  DriftOptions o;
  o.z_threshold = z_threshold;
  Check(o.Validate());  // the CLI's check of --z (CompareResults checks again)
  const DriftReport d = Value(CompareResults(a, b, o));
  return DriftToYaml(d);
}

// The noise file of `abical noise LOG [--rate HZ] [--longest-still]`: the
// noise terms and the Allan table (docs/noise.md), with the GIL released.
std::string NoiseText(const std::string& path, double rate_hz, bool longest_still) {
  AllanOptions o;
  o.rate_hz = rate_hz;
  o.longest_still = longest_still;
  return AllanToYaml(Value(AnalyzeAllanLog(path, o)));
}

}  // namespace
}  // namespace abical

PYBIND11_MODULE(_abical, m) {
  using namespace abical;
  m.doc() = "abical: calibration of accelerometer triads (the C++ library; use the abical package)";
  py::register_exception<Error>(m, "Error", PyExc_ValueError);
  m.attr("__version__") = VersionString();
  m.def("calibrate_text", &CalibrateText, py::arg("config"), py::arg("config_is_path"),
        py::arg("data_path"), py::call_guard<py::gil_scoped_release>());
  m.def("check_result",
        [](const std::string& text, const std::string& source) { ParseResult(text, source); });
  m.def("yaml_to_json", [](const std::string& text, const std::string& source) {
    return Value(YamlToJson(text, source));
  });
  m.def("design_text", &DesignText, py::call_guard<py::gil_scoped_release>());
  m.def("simulate_text", &SimulateText, py::call_guard<py::gil_scoped_release>());
  m.def("apply", &Apply);
  // The CSV field quoting the library's reader reads back (for the data a
  // dict of columns is written as).
  m.def("csv_quote", [](const std::string& text) { return CsvQuote(text); });
  m.def("compare_text", &CompareText);
  m.def("noise_text", &NoiseText, py::arg("path"), py::arg("rate_hz"), py::arg("longest_still"),
        py::call_guard<py::gil_scoped_release>());
}
