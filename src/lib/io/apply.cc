#include "abical/apply.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <ceres/jet.h>
#include <Eigen/Dense>

#include "abical/ingest.h"
#include "estimation/thermal.h"
#include "ingest/csv_text.h"
#include "util/io_util.h"

namespace abical {
namespace {

constexpr int kTriadParams = 15;  // bias, scale, mis, k2: what TriadOutput reads

template <typename T>
T Inclination(const Vec3<T>& f) {
  using std::atan2;
  using std::sqrt;
  // g = -f; sqrt(g_x^2 + g_y^2) = sqrt(f_x^2 + f_y^2).
  return atan2(sqrt(f[0] * f[0] + f[1] * f[1]), -f[2]);
}

template <typename T>
T Toolface(const Vec3<T>& f) {
  using std::atan2;
  return atan2(f[1], f[0]);
}

// The output's names of the input's other columns: as written, unless the
// name is one of the output's own, then "input_" before it (until unique).
std::vector<std::string> CarriedNames(const std::vector<std::string>& extra,
                                      const std::string& own_header) {
  std::vector<std::string> taken;
  std::string_view rest = own_header;
  while (!rest.empty()) {
    const size_t comma = rest.find(',');
    taken.emplace_back(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
  }
  std::vector<std::string> out;
  for (const std::string& name : extra) {
    std::string n = name;
    while (std::find(taken.begin(), taken.end(), n) != taken.end()) n = "input_" + n;
    taken.push_back(n);
    out.push_back(n);
  }
  return out;
}

double Degrees0To360(double rad) {
  double d = rad / kDegToRad;
  if (d < 0.0) d += 360.0;
  if (d >= 360.0) d -= 360.0;
  return d;
}

}  // namespace

double InclinationDeg(const Eigen::Vector3d& f_g) { return Inclination<double>(f_g) / kDegToRad; }

double ToolfaceDeg(const Eigen::Vector3d& f_g) {
  if (f_g[0] == 0.0 && f_g[1] == 0.0) return std::numeric_limits<double>::quiet_NaN();
  return Degrees0To360(Toolface<double>(f_g));
}

AppliedReading ApplyCalibration(const CalibrationResult& r, const Eigen::Vector3d& v,
                                const Eigen::Matrix3d& v_cov) {
  AppliedReading out;
  const Calibration& c = r.calibration;
  out.f_g = CorrectReading(c, v);

  // A = dv/df and B = dv/dp of the one model at (p, f).
  using J = ceres::Jet<double, kTriadParams + 3>;
  J p[kTriadParams];
  for (int i = 0; i < kTriadParams; ++i) p[i] = J(c.Get(ParamFromIndex(i)), i);
  const Vec3<J> fj(J(out.f_g[0], kTriadParams), J(out.f_g[1], kTriadParams + 1),
                   J(out.f_g[2], kTriadParams + 2));
  const Vec3<J> vj = TriadOutput<J>(p + Index(pid::kBiasX), p + Index(pid::kScaleX),
                                    p + Index(pid::kMisXY), p + Index(pid::kK2X), fj);
  Eigen::Matrix3d a;
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(3, r.estimated.size());
  for (int i = 0; i < 3; ++i) {
    a.row(i) = vj[i].v.tail<3>().transpose();
    for (size_t k = 0; k < r.estimated.size(); ++k) {
      const int id = Index(r.estimated[k]);
      if (id < kTriadParams) b(i, k) = vj[i].v[id];  // table errors do not enter
    }
  }
  const Eigen::Matrix3d a_inv = a.inverse();
  Eigen::Matrix3d cal = Eigen::Matrix3d::Zero();
  if (r.cov_estimated.rows() == b.cols()) cal = b * r.cov_estimated * b.transpose();
  out.f_cov_calibration = a_inv * cal * a_inv.transpose();
  out.f_cov = a_inv * (v_cov + cal) * a_inv.transpose();
  out.f_sigma = out.f_cov.diagonal().cwiseMax(0.0).cwiseSqrt();

  using J3 = ceres::Jet<double, 3>;
  const Vec3<J3> f3(J3(out.f_g[0], 0), J3(out.f_g[1], 1), J3(out.f_g[2], 2));
  const J3 inc = Inclination<J3>(f3);
  out.inclination_deg = inc.a / kDegToRad;
  out.inclination_sigma_deg = std::sqrt(std::max(0.0, inc.v.dot(out.f_cov * inc.v))) / kDegToRad;
  if (out.f_g[0] == 0.0 && out.f_g[1] == 0.0) {
    out.toolface_deg = out.toolface_sigma_deg = std::numeric_limits<double>::quiet_NaN();
  } else {
    const J3 tf = Toolface<J3>(f3);
    out.toolface_deg = Degrees0To360(tf.a);
    out.toolface_sigma_deg = std::sqrt(std::max(0.0, tf.v.dot(out.f_cov * tf.v))) / kDegToRad;
  }
  return out;
}

Expected<Eigen::Vector3d> ResolveRowSigma(const CalibrationResult& r,
                                          const Eigen::Vector3d& row_sigma) {
  Eigen::Vector3d sigma = row_sigma;
  for (int i = 0; i < 3; ++i) {
    if (sigma[i] < 0.0 && !std::isinf(sigma[i])) sigma[i] = r.fit.noise_sigma[i];
    if (!std::isfinite(sigma[i])) {
      return InvalidInput("the per-row noise sigma of axis " + std::string(1, "xyz"[i]) +
                          " is not finite (row_sigma, --row-sigma)");
    }
  }
  return sigma;
}

Status ApplyCalibrationCsvTo(const CalibrationResult& r, const std::string& csv_path,
                             const ApplyOptions& options,
                             const std::function<void(std::string_view)>& sink) {
  auto resolved = ResolveRowSigma(r, options.row_sigma);
  if (!resolved.ok()) return resolved.status();
  const Eigen::Vector3d sigma = *resolved;
  const Eigen::Matrix3d v_cov = sigma.cwiseProduct(sigma).asDiagonal();
  CsvSpec spec;
  spec.required = {"vx", "vy", "vz"};
  // temp_c: thermal results; time_s and temp_c are carried to the output so
  // that its rows line up with the input log.
  spec.optional = {"tilt_deg", "rotary_deg", "temp_c", "time_s"};
  spec.text_column = "position";
  spec.columns = options.columns;
  spec.pass_extra = true;  // every other input column goes to the output too
  CsvHeaderInfo header;
  // Row by row into pieces of about 1 MiB: constant memory for any file.
  constexpr size_t kPiece = 1 << 20;
  std::string out;
  out.reserve(kPiece + 1024);
  bool first = true;
  bool with_tilt = false, with_rotary = false, with_time = false, with_temp = false;
  CalibrationResult at;  // r at at_temp_c (thermal results only)
  double at_temp_c = NAN;
  Status s = ReadCsvFile(
      csv_path, spec,
      [&](const CsvRow& row) -> Status {
        if (first) {
          with_tilt = header.present[3];
          with_rotary = header.present[4];
          with_temp = header.present[5];
          with_time = header.present[6];
          std::string own;
          if (header.has_text_column) own += "position,";
          if (with_tilt) own += "tilt_deg,";
          if (with_rotary) own += "rotary_deg,";
          own +=
              "fx_g,fy_g,fz_g,fx_sigma_g,fy_sigma_g,fz_sigma_g,inclination_deg,"
              "inclination_sigma_deg,toolface_deg,toolface_sigma_deg";
          // The input's time, temperature and other columns, carried last (rows
          // line up with the log).
          if (with_time) own += ",time_s";
          if (with_temp) own += ",temp_c";
          out += own;
          for (const std::string& n : CarriedNames(header.extra_names, own))
            out += "," + CsvTextCell(n);
          out += "\n";
          first = false;
        }
        const Eigen::Vector3d v(row.values[0], row.values[1], row.values[2]);
        if (!r.thermal.Empty() && !header.present[5]) {
          return InvalidInput(csv_path + ": a thermal calibration needs each row's temp_c");
        }
        // A thermal result is applied at each row's temperature (AtTemperature).
        if (!r.thermal.Empty() && row.values[5] != at_temp_c) {
          at_temp_c = row.values[5];
          if (!std::isfinite(at_temp_c)) {
            return InvalidInput(csv_path + ":" + std::to_string(row.line) +
                                ": temp_c is missing or not finite");
          }
          at = AtTemperature(r, at_temp_c);
        }
        const AppliedReading a = ApplyCalibration(r.thermal.Empty() ? r : at, v, v_cov);
        if (!a.f_g.allFinite()) {
          return InvalidInput(csv_path + ":" + std::to_string(row.line) +
                              ": the reading is outside the calibration's range (k2 has no "
                              "real inverse there)");
        }
        if (header.has_text_column) out += CsvTextCell(row.text) + ",";
        auto cell = [](double x) { return std::isfinite(x) ? FormatDouble(x) : std::string(""); };
        if (with_tilt) out += cell(row.values[3]) + ",";
        if (with_rotary) out += cell(row.values[4]) + ",";
        for (int i = 0; i < 3; ++i) out += FormatDouble(a.f_g[i]) + ",";
        for (int i = 0; i < 3; ++i) out += FormatDouble(a.f_sigma[i]) + ",";
        auto num = [](double x) { return std::isfinite(x) ? FormatDouble(x) : std::string("nan"); };
        out += num(a.inclination_deg) + "," + num(a.inclination_sigma_deg) + "," +
               num(a.toolface_deg) + "," + num(a.toolface_sigma_deg);
        if (with_time) out += "," + cell(row.values[6]);
        if (with_temp) out += "," + cell(row.values[5]);
        for (size_t k = 0; k < header.extra_names.size(); ++k)
          out += "," + CsvTextCell(CsvUnquote(row.extra[k]));
        out += "\n";
        if (out.size() >= kPiece) {
          sink(out);
          out.clear();
        }
        return Status::Ok();
      },
      &header);
  if (!s.ok()) return s;
  if (!out.empty()) sink(out);
  return Status::Ok();
}

Expected<std::string> ApplyCalibrationCsv(const CalibrationResult& r, const std::string& csv_path,
                                          const ApplyOptions& options) {
  std::string text;
  Status s = ApplyCalibrationCsvTo(r, csv_path, options,
                                   [&](std::string_view piece) { text.append(piece); });
  if (!s.ok()) return s;
  return text;
}

}  // namespace abical
