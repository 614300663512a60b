#include "abical/design.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include <Eigen/Dense>

#include "abical/model.h"
#include "abical/status.h"
#include "model/jacobian.h"
#include "model/observability.h"
#include "noise/observation_noise.h"
#include "util/golden_section.h"
#include "util/io_util.h"

namespace abical {

double LinearInfoDet4(const std::vector<Position>& positions) {
  const Calibration ideal;
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  for (const Position& p : positions) {
    Eigen::Vector4d h;
    h.head<3>() = SpecificForceBody(ideal, p.tilt_deg, p.rotary_deg);
    h[3] = 1.0;
    a += h * h.transpose();
  }
  return a.determinant();
}

double LinearInfoDet12(const std::vector<Position>& positions) {
  return std::pow(LinearInfoDet4(positions), 3);
}

double LinearInfoDet4Bound(int n) { return std::pow(static_cast<double>(n), 4) / 27.0; }

double LinearDEfficiency(const std::vector<Position>& positions) {
  const double d = LinearInfoDet4(positions);
  if (!(d > 0.0)) return 0.0;
  // (d^3 / bound^3)^(1/12) = (d / bound)^(1/4)
  return std::pow(d / LinearInfoDet4Bound(static_cast<int>(positions.size())), 0.25);
}

Status CheckTiltSweep(double from_deg, double to_deg, double step_deg) {
  const std::string lim = FormatDouble(limits::kMaxSweepAbsDeg);
  if (!std::isfinite(from_deg) || !std::isfinite(to_deg) || !std::isfinite(step_deg)) {
    return InvalidInput("FROM, TO and STEP must be finite numbers of degrees");
  }
  if (std::abs(from_deg) > limits::kMaxSweepAbsDeg || std::abs(to_deg) > limits::kMaxSweepAbsDeg) {
    return InvalidInput("FROM and TO must be within +-" + lim + " deg");
  }
  if (!(step_deg > 0.0) || !(to_deg >= from_deg)) {
    return InvalidInput("expected FROM <= TO and STEP > 0");
  }
  const double n = std::floor((to_deg - from_deg) / step_deg + 1e-9) + 1.0;
  if (n > limits::kMaxSweepPoints) {
    return InvalidInput("STEP " + FormatDouble(step_deg) + " gives " + FormatDouble(n) +
                        " rows; the limit is " + std::to_string(limits::kMaxSweepPoints));
  }
  return Status::Ok();
}

std::vector<TiltSweepRow> SweepEightTilt(double from_deg, double to_deg, double step_deg) {
  std::vector<TiltSweepRow> rows;
  if (!CheckTiltSweep(from_deg, to_deg, step_deg).ok()) return rows;
  const int n = static_cast<int>(std::floor((to_deg - from_deg) / step_deg + 1e-9)) + 1;
  for (int i = 0; i < n; ++i) {
    const double t = from_deg + i * step_deg;
    const Scheme s = EightPositionScheme(t);
    rows.push_back({t, LinearInfoDet12(s.positions), LinearDEfficiency(s.positions)});
  }
  return rows;
}

double OptimalEightTiltDeg() {
  return GoldenSectionMax([](double t) { return LinearInfoDet4(EightPositionScheme(t).positions); },
                          1.0, 89.0, 1e-10);
}

// ---------------------------------------------------------------------------
// Analysis under the full model.

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A parameter whose weight in a null direction (unit vector in the
// normalised parameter space) exceeds this is not estimable; the same
// threshold as the components observability.h keeps.
constexpr double kNullComponent = 1e-6;
// Alias entries below this (people's units per unit error) are rounding of
// exact zeros (~1e-15 and smaller); reported as 0 so that "no effect" reads so.
constexpr double kAliasChop = 1e-9;

double Chop(double v) { return std::abs(v) < kAliasChop ? 0.0 : v; }

Calibration NominalSensor(const DesignModel& m) {
  Calibration c;
  c.scale = {m.nominal_scale, m.nominal_scale, m.nominal_scale};
  return c;
}

// Rows of the model's Jacobian for `ids`, raw and whitened (L^-1 J_k with
// Sigma_k = L L^T), stacked over the positions.
struct StackedJacobian {
  Eigen::MatrixXd raw;
  Eigen::MatrixXd white;
};

StackedJacobian Stack(const std::vector<Position>& positions, const DesignModel& m,
                      const std::vector<ParamId>& ids) {
  const Calibration at = NominalSensor(m);
  const std::vector<Eigen::Matrix3d> cov =
      PlannedObservationNoise(positions, at, m.sigma, m.samples, m.angle_sigma_arcsec);
  StackedJacobian out;
  const int n = static_cast<int>(positions.size());
  out.raw.resize(3 * n, ids.size());
  out.white.resize(3 * n, ids.size());
  for (int k = 0; k < n; ++k) {
    const ModelJacobian mj = EvaluateModelJacobian(at, positions[k]);
    const Eigen::Matrix3d l = cov[k].llt().matrixL();
    for (size_t c = 0; c < ids.size(); ++c) {
      out.raw.block<3, 1>(3 * k, c) = mj.params.col(Index(ids[c]));
    }
    if (!ids.empty()) {  // Eigen's solve on a 0-column block binds a null reference (UBSan)
      out.white.middleRows(3 * k, 3) =
          l.triangularView<Eigen::Lower>().solve(out.raw.middleRows(3 * k, 3));
    }
  }
  return out;
}

// Relative units: x_file = RelativeFactor * x_rel.
double RelativeFactor(ParamId id, double nominal_scale) {
  return IsAngle(id) ? 1.0 : nominal_scale;
}

// The unit of one alias column: 1 arcsec of an angle, 1 ppm (1e-6 rad/rad)
// of a step size, 1 ug/g^2 of a nonlinearity; short for the table header.
std::string AliasUnitLabel(ParamId id, bool short_form) {
  if (IsStepSize(id)) return short_form ? " 1ppm" : "1 ppm";
  if (IsAngle(id)) return short_form ? " 1\"" : "1 arcsec";
  return short_form ? " 1ug/g2" : "1 ug/g^2";
}

std::string YamlNumber(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  return FormatDouble(v);
}

}  // namespace

std::vector<ParamId> DesignModel::FreeParams() const {
  std::vector<ParamId> ids;
  for (ParamId id : TriadLinearParams()) ids.push_back(id);
  if (nonlinearity)
    for (ParamId id : {pid::kK2X, pid::kK2Y, pid::kK2Z}) ids.push_back(id);
  std::vector<ParamId> table = turntable;
  std::sort(table.begin(), table.end());
  table.erase(std::unique(table.begin(), table.end()), table.end());
  ids.insert(ids.end(), table.begin(), table.end());
  if (drift)
    for (ParamId id : DriftParams()) ids.push_back(id);
  return ids;
}

std::vector<ParamId> DesignModel::UnmodelledErrors() const {
  std::vector<ParamId> ids;
  if (!nonlinearity)
    for (ParamId id : {pid::kK2X, pid::kK2Y, pid::kK2Z}) ids.push_back(id);
  for (ParamId id : TableParams()) {
    if (std::find(turntable.begin(), turntable.end(), id) == turntable.end()) ids.push_back(id);
  }
  return ids;
}

Status DesignModel::Validate() const {
  std::vector<std::string> e;
  if (!(sigma > 0.0) || !std::isfinite(sigma))
    e.push_back("noise sigma must be > 0 (the information matrix is Sigma^-1 weighted)");
  if (samples < 1) e.push_back("samples per position must be >= 1");
  if (!(angle_sigma_arcsec >= 0.0) || !std::isfinite(angle_sigma_arcsec))
    e.push_back("angle-setting sigma must be >= 0");
  if (!(nominal_scale > 0.0) || !std::isfinite(nominal_scale))
    e.push_back("nominal scale must be > 0");
  for (ParamId id : turntable) {
    if (Index(id) < 0 || Index(id) >= kNumParams || BlockOf(id) != Block::kTable)
      e.push_back("turntable list holds a parameter that is not a turntable error");
  }
  if (!e.empty()) return InvalidInput(JoinLines(e));
  return Status::Ok();
}

// units.h at the design's linearisation point: every axis at the nominal scale.
double PeopleFactor(ParamId id, double nominal_scale) {
  return PeopleFactorOf(id, nominal_scale, nominal_scale);
}

const char* PeopleUnit(ParamId id) { return PeopleUnitOf(id); }

Eigen::MatrixXd DesignInformation(const std::vector<Position>& positions,
                                  const DesignModel& model) {
  const Eigen::MatrixXd jw = Stack(positions, model, model.FreeParams()).white;
  return jw.transpose() * jw;
}

Eigen::MatrixXd PositionInformation(const Position& position, const DesignModel& model) {
  return DesignInformation({position}, model);
}

double LinearBestLogDet(int num_positions, const DesignModel& model) {
  // M = T^T (I3 (x) sum h h^T / var) T, T = d(linear unknowns)/d(parameters).
  const double var = model.sigma * model.sigma / std::max(1, model.samples);
  const double det_t = LinearUnknownsJacobian(NominalSensor(model)).determinant();
  return 2.0 * std::log(std::abs(det_t)) + 3.0 * std::log(LinearInfoDet4Bound(num_positions)) -
         12.0 * std::log(var);
}

Expected<DesignAnalysis> AnalyzeDesign(const std::vector<Position>& positions,
                                       const DesignModel& model,
                                       std::optional<double> reference_log_det) {
  Status valid = model.Validate();
  if (!valid.ok()) return valid;
  if (positions.empty()) return InvalidInput("the design has no positions");
  DesignAnalysis a;
  a.free = model.FreeParams();
  const int p = static_cast<int>(a.free.size());
  const int n = static_cast<int>(positions.size());
  a.num_positions = n;
  a.num_measurements = 3 * n;
  const StackedJacobian j = Stack(positions, model, a.free);

  const RankAnalysis ra = AnalyzeRank(j.white, a.free);
  a.rank = ra.rank;
  for (const NullDirection& d : ra.null_directions) a.unobservable.push_back(DescribeDirection(d));

  // Normalised columns: Jn = Jw D^-1. Padded to p rows so that the SVD has p
  // singular values when 3N < p.
  Eigen::VectorXd col_norm(p);
  Eigen::MatrixXd jn = Eigen::MatrixXd::Zero(std::max(3 * n, p), p);
  for (int c = 0; c < p; ++c) {
    col_norm[c] = j.white.col(c).norm();
    if (col_norm[c] > 0.0) jn.block(0, c, 3 * n, 1) = j.white.col(c) / col_norm[c];
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(jn, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  const Eigen::MatrixXd& v = svd.matrixV();
  a.condition_number = a.FullRank() ? std::pow(sv[0] / sv[p - 1], 2) : kInf;

  // Predicted sigma by the pseudo-inverse; exact for every parameter outside
  // the null space (an estimable function), infinite for the others.
  Eigen::MatrixXd cov_n = Eigen::MatrixXd::Zero(p, p);
  for (int i = 0; i < a.rank; ++i) cov_n += v.col(i) * v.col(i).transpose() / (sv[i] * sv[i]);
  double log_det = 0.0, log_rel = 0.0, trace_rel = 0.0;
  for (int c = 0; c < p; ++c) {
    ParamSigma ps;
    ps.id = a.free[c];
    double null_weight = 0.0;
    for (int i = a.rank; i < p; ++i) null_weight = std::max(null_weight, std::abs(v(c, i)));
    ps.estimable = col_norm[c] > 0.0 && null_weight <= kNullComponent;
    ps.sigma = ps.estimable ? std::sqrt(cov_n(c, c)) / col_norm[c] : kInf;
    ps.sigma_people = ps.sigma * PeopleFactor(ps.id, model.nominal_scale);
    a.sigma.push_back(ps);
    const double rel = RelativeFactor(ps.id, model.nominal_scale);
    log_det += 2.0 * std::log(col_norm[c]);
    log_rel += 2.0 * std::log(rel);
    trace_rel += std::pow(ps.sigma / rel, 2);
  }
  for (int i = 0; i < p; ++i) log_det += 2.0 * std::log(sv[i]);
  if (!a.FullRank()) log_det = -kInf;
  a.log10_det = log_det / std::log(10.0);
  a.d_criterion = a.FullRank() ? std::exp((log_det + log_rel) / p) : 0.0;
  a.a_criterion = a.FullRank() ? trace_rel : kInf;
  if (a.FullRank()) {
    Eigen::MatrixXd m_rel = j.white.transpose() * j.white;
    for (int c = 0; c < p; ++c) {
      const double rel = RelativeFactor(a.free[c], model.nominal_scale);
      m_rel.row(c) *= rel;
      m_rel.col(c) *= rel;
    }
    a.e_criterion =
        std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m_rel, Eigen::EigenvaluesOnly)
                          .eigenvalues()[0]);
  }

  std::optional<double> ref;
  if (model.IsLinear12()) {
    ref = LinearBestLogDet(n, model);
    a.d_reference = "bound N^4/27";
  } else if (reference_log_det) {
    ref = reference_log_det;
    a.d_reference = "optimiser";
  }
  // A singular design has efficiency 0 against any reference.
  a.d_efficiency = !a.FullRank() ? 0.0
                   : ref         ? std::exp((log_det - *ref) / p)
                                 : std::numeric_limits<double>::quiet_NaN();

  // A = (J^T W J)^-1 J^T W J_u by least squares on the whitened rows.
  if (a.FullRank()) {
    const std::vector<ParamId> unmodelled = model.UnmodelledErrors();
    const StackedJacobian ju = Stack(positions, model, unmodelled);
    const auto qr = j.white.colPivHouseholderQr();
    for (size_t u = 0; u < unmodelled.size(); ++u) {
      AliasColumn col;
      col.error_id = unmodelled[u];
      // 1 arcsec or 1 ug/g^2 in file units.
      col.unit_file = 1.0 / PeopleFactor(col.error_id, model.nominal_scale);
      const Eigen::VectorXd alias = qr.solve(ju.white.col(u)) * col.unit_file;
      for (int c = 0; c < p; ++c) {
        col.bias_people.push_back(Chop(alias[c] * PeopleFactor(a.free[c], model.nominal_scale)));
      }
      const Eigen::VectorXd r = ju.raw.col(u) * col.unit_file - j.raw * alias;
      const double to_ug = PeopleFactor(pid::kBiasX, model.nominal_scale);  // a reading as ug
      col.residual_rms_people = Chop(std::sqrt(r.squaredNorm() / r.size()) * to_ug);
      col.residual_max_people = Chop(r.cwiseAbs().maxCoeff() * to_ug);
      col.residual_chi = Chop((ju.white.col(u) * col.unit_file - j.white * alias).norm());
      a.alias.push_back(col);
    }
  }
  return a;
}

std::string FormatDesignAnalysis(const DesignAnalysis& a, const DesignModel& model) {
  std::ostringstream o;
  char buf[256];
  std::string extra;
  for (ParamId id : a.free)
    if (Index(id) >= kNumTriadLinear)
      extra += (extra.empty() ? " + " : ", ") + std::string(ParamName(id));
  std::snprintf(buf, sizeof(buf),
                "model: %zu free parameters (12%s); noise %g per sample, %d samples, angle "
                "noise %g arcsec; nominal scale %g\n",
                a.free.size(), extra.c_str(), model.sigma, model.samples, model.angle_sigma_arcsec,
                model.nominal_scale);
  o << buf;
  std::snprintf(buf, sizeof(buf),
                "positions %d, measurements %d: rank %d of %zu, condition number %.6g\n",
                a.num_positions, a.num_measurements, a.rank, a.free.size(), a.condition_number);
  o << buf;
  std::snprintf(buf, sizeof(buf),
                "criteria (relative units): D = %.6g, A = %.6g, E = %.6g; log10|M| = %.6g\n",
                a.d_criterion, a.a_criterion, a.e_criterion, a.log10_det);
  o << buf;
  if (!a.FullRank()) {
    o << "D-efficiency = 0 (the design is singular for these free parameters)\n";
  } else if (a.d_reference.empty()) {
    o << "D-efficiency: no reference (run with --optimize to find one)\n";
  } else {
    std::snprintf(buf, sizeof(buf), "D-efficiency = %.9f (against %s)\n", a.d_efficiency,
                  a.d_reference == "optimiser"
                      ? "the best design the optimiser finds for this model"
                      : "the bound N^4/27 of the 12-parameter model");
    o << buf;
  }
  for (const std::string& u : a.unobservable) o << "unobservable: " << u << "\n";
  o << "\npredicted sigma (1 sigma of the calibration):\n";
  std::snprintf(buf, sizeof(buf), "  %-16s %14s %14s\n", "parameter", "file units", "people");
  o << buf;
  for (const ParamSigma& s : a.sigma) {
    if (s.estimable) {
      std::snprintf(buf, sizeof(buf), "  %-16s %14.6g %10.4f %s\n", ParamName(s.id), s.sigma,
                    s.sigma_people, PeopleUnit(s.id));
    } else {
      std::snprintf(buf, sizeof(buf), "  %-16s %14s %14s\n", ParamName(s.id), "unobservable", "-");
    }
    o << buf;
  }
  if (!a.alias.empty()) {
    o << "\nalias: bias in each estimated parameter per unit of each unmodelled error\n";
    std::snprintf(buf, sizeof(buf), "  %-16s", "per");
    o << buf;
    for (const AliasColumn& c : a.alias) {
      const std::string h = std::string(ParamName(c.error_id)) + AliasUnitLabel(c.error_id, true);
      std::snprintf(buf, sizeof(buf), " %18s", h.c_str());
      o << buf;
    }
    o << "\n";
    for (size_t r = 0; r < a.free.size(); ++r) {
      std::snprintf(buf, sizeof(buf), "  %-16s", ParamName(a.free[r]));
      o << buf;
      for (const AliasColumn& c : a.alias) {
        std::snprintf(buf, sizeof(buf), " %11.4f %-6s", c.bias_people[r], PeopleUnit(a.free[r]));
        o << buf;
      }
      o << "\n";
    }
    const char* rows[] = {"residual rms ug", "residual max ug", "residual chi"};
    for (int k = 0; k < 3; ++k) {
      std::snprintf(buf, sizeof(buf), "  %-16s", rows[k]);
      o << buf;
      for (const AliasColumn& c : a.alias) {
        const double v = k == 0   ? c.residual_rms_people
                         : k == 1 ? c.residual_max_people
                                  : c.residual_chi;
        std::snprintf(buf, sizeof(buf), " %11.4f %-6s", v, "");
        o << buf;
      }
      o << "\n";
    }
    o << "(a residual of 0: the fit absorbs that error completely and no residual test can "
         "see it;\n residual chi: its size in sigma of the whitened residuals)\n";
  }
  return o.str();
}

std::string DesignAnalysisYaml(const DesignAnalysis& a, const DesignModel& model, int indent) {
  const std::string i0(indent, ' '), i1(indent + 2, ' '), i2(indent + 4, ' ');
  std::ostringstream o;
  o << i0 << "free_parameters: [";
  for (size_t k = 0; k < a.free.size(); ++k) o << (k ? ", " : "") << ParamName(a.free[k]);
  o << "]\n";
  o << i0 << "noise: {sigma: " << YamlNumber(model.sigma) << ", samples: " << model.samples
    << ", angle_sigma_arcsec: " << YamlNumber(model.angle_sigma_arcsec)
    << ", nominal_scale: " << YamlNumber(model.nominal_scale) << "}\n";
  o << i0 << "num_positions: " << a.num_positions << "\n";
  o << i0 << "num_measurements: " << a.num_measurements << "\n";
  o << i0 << "rank: " << a.rank << "\n";
  o << i0 << "num_free: " << a.free.size() << "\n";
  o << i0 << "condition_number: " << YamlNumber(a.condition_number) << "\n";
  o << i0 << "log10_det: " << YamlNumber(a.log10_det) << "\n";
  o << i0 << "d_criterion: " << YamlNumber(a.d_criterion) << "\n";
  o << i0 << "a_criterion: " << YamlNumber(a.a_criterion) << "\n";
  o << i0 << "e_criterion: " << YamlNumber(a.e_criterion) << "\n";
  o << i0 << "d_efficiency: " << YamlNumber(a.d_efficiency) << "\n";
  o << i0 << "d_efficiency_reference: " << QuoteYamlString(a.d_reference) << "\n";
  o << i0 << "unobservable: [";
  for (size_t k = 0; k < a.unobservable.size(); ++k)
    o << (k ? ", " : "") << QuoteYamlString(a.unobservable[k]);
  o << "]\n";
  o << i0 << "predicted_sigma:   # sigma in file units; people in ug, ppm, ug/g^2, arcsec\n";
  for (const ParamSigma& s : a.sigma) {
    o << i1 << ParamName(s.id) << ": {sigma: " << YamlNumber(s.sigma)
      << ", people: " << YamlNumber(s.sigma_people) << ", unit: " << PeopleUnit(s.id) << "}\n";
  }
  o << i0 << "alias:   # bias in people's units per 1 arcsec (1 ug/g^2, 1 ppm) of each error\n";
  if (a.alias.empty()) o << i1 << "{}\n";
  for (const AliasColumn& c : a.alias) {
    o << i1 << ParamName(c.error_id) << ":\n";
    o << i2 << "per: " << AliasUnitLabel(c.error_id, false) << "\n";
    o << i2 << "bias: {";
    for (size_t k = 0; k < a.free.size(); ++k)
      o << (k ? ", " : "") << ParamName(a.free[k]) << ": " << YamlNumber(c.bias_people[k]);
    o << "}\n";
    o << i2 << "residual_rms_ug: " << YamlNumber(c.residual_rms_people) << "\n";
    o << i2 << "residual_max_ug: " << YamlNumber(c.residual_max_people) << "\n";
    o << i2 << "residual_chi: " << YamlNumber(c.residual_chi) << "\n";
  }
  return o.str();
}

}  // namespace abical
