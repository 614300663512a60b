#include "abical/model.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace abical {
namespace {

constexpr double kMicro = 1e6;
// The standard g (gravity_fit.h's kStandardGravityMs2; units.h stays on model.h).
constexpr double kStandardG = 9.80665;

std::string Printf(const char* fmt, double v) {
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

std::string Shortest(double v) {
  char b[64];
  const auto r = std::to_chars(b, b + sizeof(b), v);
  return std::string(b, r.ptr);
}

}  // namespace

std::string FileUnit(ParamId id, const std::string& output_unit) {
  switch (BlockOf(id)) {
    case Block::kBias:
      return output_unit;
    case Block::kScale:
      return output_unit + "/g";
    case Block::kK2:
      return output_unit + "/g^2";
    case Block::kDrift:
      return output_unit + "/s";
    case Block::kMis:
    case Block::kTable:
      break;
  }
  return IsStepSize(id) ? "rad/rad" : "rad";
}

const char* PeopleUnitOf(ParamId id) {
  switch (BlockOf(id)) {
    case Block::kBias:
      return "ug";
    case Block::kScale:
      return "ppm";
    case Block::kK2:
      return "ug/g^2";
    case Block::kDrift:
      return "ug/s";
    case Block::kMis:
    case Block::kTable:
      break;
  }
  return IsStepSize(id) ? "ppm" : "arcsec";
}

double AxisScaleOf(ParamId id, const Calibration& c) {
  switch (BlockOf(id)) {
    case Block::kBias:
    case Block::kK2:
    case Block::kDrift:
      return c.scale[IndexInBlock(id)];
    case Block::kScale:
      return c.Get(id);
    case Block::kMis:
    case Block::kTable:
      break;
  }
  return 1.0;
}

double PeopleFactorOf(ParamId id, double axis_scale, double nominal_scale) {
  switch (BlockOf(id)) {
    case Block::kBias:
    case Block::kK2:
    case Block::kDrift:
      return kMicro / axis_scale;
    case Block::kScale:
      return kMicro / std::copysign(std::abs(nominal_scale), axis_scale);
    case Block::kMis:
    case Block::kTable:
      break;
  }
  return IsStepSize(id) ? kMicro : kRadToArcsec;
}

double PeopleZeroOf(ParamId id, double axis_scale, double nominal_scale) {
  return BlockOf(id) == Block::kScale ? std::copysign(std::abs(nominal_scale), axis_scale) : 0.0;
}

PeopleValue PeopleValueOf(ParamId id, double value, double sigma, double axis_scale,
                          double nominal_scale) {
  const double f = PeopleFactorOf(id, axis_scale, nominal_scale);
  if (BlockOf(id) == Block::kScale) {
    // v / (+-nominal) - 1, written so that v = +-nominal reads exactly 0.
    const double zero = PeopleZeroOf(id, axis_scale, nominal_scale);
    return {(value / zero - 1.0) * kMicro, sigma * std::abs(f), PeopleUnitOf(id)};
  }
  return {value * f, sigma * std::abs(f), PeopleUnitOf(id)};
}

PeopleValue PeopleChangeOf(ParamId id, double change, double sigma, double axis_scale,
                           double nominal_scale) {
  const double f = PeopleFactorOf(id, axis_scale, nominal_scale);
  return {change * f, sigma * std::abs(f), PeopleUnitOf(id)};
}

std::string FormatPeopleNumber(double value) { return Printf("%+.3f", value); }

std::string FormatPeopleSigma(double sigma) { return Printf("%.3f", sigma); }

std::string FormatValueSigma(const PeopleValue& p) {
  return FormatPeopleNumber(p.value) + " +- " + FormatPeopleSigma(p.sigma) + " " + p.unit;
}

std::string PeopleUnitsLegend(const std::string& output_unit, double nominal_scale) {
  return "bias for people: bias/scale in ug; scale: (scale/nominal - 1) in ppm against nominal " +
         Shortest(nominal_scale) + " " + output_unit + "/g; angles in arcsec.";
}

ReadingUnits ResolveReadingUnits(const std::string& output_unit, double nominal_scale,
                                 const std::string& gravity_unit) {
  if (gravity_unit == "m/s2" && output_unit == "g" && nominal_scale == 1.0) {
    return {"m/s2", kStandardG};
  }
  return {output_unit, nominal_scale};
}

}  // namespace abical
