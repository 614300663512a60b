#include "abical/result.h"

#include <cmath>
#include <cstdio>

#include <Eigen/LU>
#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include "util/io_util.h"

namespace abical {
namespace {

Status CheckLinear(const CalibrationResult& r) {
  if (r.model == "thermal") {
    return InvalidInput("export: a thermal calibration has no single K and bias to export");
  }
  for (double k2 : r.calibration.k2) {
    if (k2 != 0.0) {
      return InvalidInput(
          "export: the calibration has a nonlinearity k2, which neither imu_tk nor imucal "
          "model; refit without --nonlinearity to export it");
    }
  }
  if (!r.K.allFinite() || std::abs(r.K.determinant()) == 0.0) {
    return InvalidInput("export: K is not finite or singular");
  }
  return Status::Ok();
}

std::string G17(double v) {
  char b[40];
  std::snprintf(b, sizeof(b), "%.17g", v);
  return b;
}

}  // namespace

Expected<std::string> ToImuTkCalib(const CalibrationResult& r, double accel_per_g) {
  if (Status s = CheckLinear(r); !s.ok()) return s;
  if (!(accel_per_g > 0) || !std::isfinite(accel_per_g)) {
    return InvalidInput("export: accel_per_g must be > 0");
  }
  const Eigen::Matrix3d m = accel_per_g * r.K.inverse();
  Eigen::HouseholderQR<Eigen::Matrix3d> qr(m);
  Eigen::Matrix3d R = qr.matrixQR().triangularView<Eigen::Upper>();
  for (int i = 0; i < 3; ++i) {
    if (R(i, i) < 0) R.row(i) *= -1.0;  // Q's column i flips with it: Q R unchanged
  }
  const Eigen::Vector3d scale = R.diagonal();
  Eigen::Matrix3d T = R * scale.cwiseInverse().asDiagonal();
  T.triangularView<Eigen::StrictlyLower>().setZero();  // exact zeros (no -0 in the file)
  const Eigen::Matrix3d S = scale.asDiagonal();
  std::string o;
  auto matrix = [&o](const Eigen::Matrix3d& a) {
    for (int i = 0; i < 3; ++i) {
      o += G17(a(i, 0)) + " " + G17(a(i, 1)) + " " + G17(a(i, 2)) + "\n";
    }
    o += "\n";
  };
  matrix(T);
  matrix(S);
  for (int i = 0; i < 3; ++i) o += G17(r.calibration.bias[i]) + "\n";
  o += "\n";
  return o;
}

Expected<std::string> ToImucalJson(const CalibrationResult& r, double accel_per_g,
                                   const std::string& accel_unit) {
  if (Status s = CheckLinear(r); !s.ok()) return s;
  if (!(accel_per_g > 0) || !std::isfinite(accel_per_g)) {
    return InvalidInput("export: accel_per_g must be > 0");
  }
  nlohmann::ordered_json j;
  auto mat = [](const Eigen::Matrix3d& a) {
    nlohmann::json m = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) m.push_back({a(i, 0), a(i, 1), a(i, 2)});
    return m;
  };
  Eigen::Matrix3d K_a = Eigen::Matrix3d::Zero(), R_a = r.K;
  for (int i = 0; i < 3; ++i) {
    const double n = r.K.row(i).norm();
    K_a(i, i) = n / accel_per_g;
    R_a.row(i) /= n;
  }
  j["acc_unit"] = EscapeNonUtf8(accel_unit);  // names: \xNN for bytes not UTF-8
  j["gyr_unit"] = nullptr;
  j["from_acc_unit"] = EscapeNonUtf8(r.output_unit);
  j["from_gyr_unit"] = nullptr;
  j["comment"] =
      "exported by abical (model " + EscapeNonUtf8(r.model) +
      "): accelerometer only; the gyroscope entries are identity and zero (not calibrated)";
  j["K_a"] = mat(K_a);
  j["R_a"] = mat(R_a);
  j["b_a"] = {r.calibration.bias[0], r.calibration.bias[1], r.calibration.bias[2]};
  j["K_g"] = mat(Eigen::Matrix3d::Identity());
  j["R_g"] = mat(Eigen::Matrix3d::Identity());
  j["K_ga"] = mat(Eigen::Matrix3d::Zero());
  j["b_g"] = {0.0, 0.0, 0.0};
  j["cal_type"] = "Ferraris";
  j["_format_version"] = "2.0.0";
  return j.dump(4) + "\n";
}

}  // namespace abical
