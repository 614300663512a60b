// abical design [CONFIG.yaml] [--scheme ...] [--tilt DEG] [--sweep-tilt FROM:TO:STEP]
#include <cstdio>
#include <iostream>
#include <sstream>

#include "abical/config.h"
#include "abical/design.h"
#include "abical/scheme.h"
#include "cli.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical design [CONFIG.yaml] [--scheme eight|twelve|FILE.yaml] [--tilt DEG] "
    "[--sweep-tilt FROM:TO:STEP]";

const std::vector<FlagSpec> kFlags = {
    {"--scheme", true, "eight, twelve or a scheme YAML (default: the config's plan.scheme)"},
    {"--tilt", true, "theta1 of the eight scheme in degrees (default 35.264)"},
    {"--sweep-tilt", true,
     "FROM:TO:STEP in degrees: the eight scheme's |M| against theta1 (the paper's Table 1)"},
};

Expected<std::vector<double>> ParseRange(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ':')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      return InvalidInput("--sweep-tilt: '" + item + "' is not a number");
    }
  }
  if (v.size() != 3 || !(v[2] > 0) || v[1] < v[0]) {
    return InvalidInput("--sweep-tilt: expected FROM:TO:STEP with FROM <= TO and STEP > 0");
  }
  return v;
}

}  // namespace

int RunDesign(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "Prints the information-matrix determinant |M| of a scheme and its "
                            "D-efficiency\n(the ratio to the best design of as many positions).",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("design", flags.status().message(), kUsage);
  Config c;
  if (flags->positional().size() == 1) {
    auto loaded = LoadConfigFile(flags->positional()[0]);
    if (!loaded.ok()) return Fail("design", loaded.status());
    c = *loaded;
  } else if (!flags->positional().empty()) {
    return UsageError("design", "at most one positional argument (the config)", kUsage);
  }
  if (flags->Has("--sweep-tilt")) {
    auto r = ParseRange(flags->Get("--sweep-tilt"));
    if (!r.ok()) return UsageError("design", r.status().message(), kUsage);
    const auto rows = SweepEightTilt((*r)[0], (*r)[1], (*r)[2]);
    std::printf("eight-position scheme: |M| of the 12-parameter linear model against theta1\n");
    std::printf("%10s %16s %14s\n", "theta1_deg", "|M|", "D-efficiency");
    size_t best = 0;
    for (size_t i = 0; i < rows.size(); ++i) {
      std::printf("%10.3f %16.6g %14.6f\n", rows[i].tilt_deg, rows[i].det12, rows[i].d_efficiency);
      if (rows[i].det12 > rows[best].det12) best = i;
    }
    const double opt = OptimalEightTiltDeg();
    std::printf("grid maximum: theta1 = %.3f deg\n", rows[best].tilt_deg);
    std::printf("continuous maximum: theta1 = %.6f deg (atan(1/sqrt(2)) = %.6f), |M| = %.6g\n",
                opt, kOptimalTiltDeg, LinearInfoDet12(EightPositionScheme(opt).positions));
    return 0;
  }
  auto tilt = flags->GetDouble("--tilt", c.plan.tilt_deg);
  if (!tilt.ok()) return UsageError("design", tilt.status().message(), kUsage);
  auto scheme = ResolveScheme(flags->Get("--scheme", c.plan.scheme), *tilt);
  if (!scheme.ok()) return Fail("design", scheme.status());
  const auto& pos = scheme->positions;
  std::printf("scheme %s: %zu positions\n", scheme->name.c_str(), pos.size());
  std::printf("|sum h h^T| = %.6g (bound for %zu positions: %.6g)\n", LinearInfoDet4(pos),
              pos.size(), LinearInfoDet4Bound(static_cast<int>(pos.size())));
  std::printf("|M| (12-parameter linear model, unit noise) = %.6g\n", LinearInfoDet12(pos));
  std::printf("D-efficiency = %.6f\n", LinearDEfficiency(pos));
  return 0;
}

}  // namespace abical::cli
