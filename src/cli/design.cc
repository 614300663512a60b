// abical design [CONFIG.yaml] [--scheme ...] [--tilt DEG] [--sweep-tilt FROM:TO:STEP]
//               [model flags] [--optimize --positions N | --smallest ...]
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "abical/config.h"
#include "abical/design.h"
#include "abical/model.h"
#include "abical/noise.h"
#include "abical/result.h"
#include "abical/status.h"
#include "cli.h"
#include "progress.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical design [CONFIG.yaml] [--scheme eight|twelve|FILE.yaml] [--tilt DEG] "
    "[--sweep-tilt FROM:TO:STEP] [--turntable LIST] [--nonlinearity] [--sigma S] "
    "[--samples N] [--angle-sigma-arcsec A] [--optimize (--positions N | --smallest) "
    "[--criterion D|A|E] [--structure free|eight] [--tilt-range FROM:TO] "
    "[--rotary-range FROM:TO] [--grid-step DEG] [--starts K] [--seed S]] "
    "[--dwell-s S [--move-s S] [--drift none|bias] [--order-for-drift]] "
    "[--noise NOISE.yaml --target bias:5ug,mis:2arcsec[,scale:10ppm] [--move-s S]] "
    "[--format text|yaml|json] [-o FILE.yaml] [--out-format yaml|json]";

const std::vector<FlagSpec> kFlags = {
    {"--scheme", true, "eight, twelve or a scheme YAML (default: the config's plan.scheme)",
     "eight|twelve|FILE"},
    {"--tilt", true, "theta1 of the eight scheme in degrees (default 35.264)", "DEG", "35.264"},
    {"--sweep-tilt", true,
     "FROM:TO:STEP in degrees: the eight scheme's |M| against theta1 (the paper's Table 1)",
     "FROM:TO:STEP"},
    {"--turntable", true,
     "turntable errors estimated: a comma list of tilt_zero, tilt_axis_level, rotary_nonorth, "
     "tilt_scale, rotary_scale, tilt_h1c, tilt_h1s, rotary_h1c, rotary_h1s; all (the nine) or "
     "none (default: model.turntable); the others are aliased",
     "LIST"},
    {"--nonlinearity", false, "estimate k2_x, k2_y, k2_z (default: model.nonlinearity)"},
    {"--sigma", true, "per-sample output noise, 1 sigma, output units (default: noise.sigma)", "S"},
    {"--samples", true, "samples averaged per position (default: plan.samples_per_position)", "N"},
    {"--angle-sigma-arcsec", true, "angle-setting noise per position, 1 sigma (default: config)",
     "A"},
    {"--optimize", false, "search for the best design instead of analysing one"},
    {"--positions", true, "N: the number of positions of the design to find", "N"},
    {"--smallest", false,
     "find the smallest N whose best design makes every free parameter "
     "observable, and that design"},
    {"--max-positions", true, "largest N tried by --smallest (default 24)", "N", "24"},
    {"--criterion", true, "D (default), A or E", "D|A|E", "D"},
    {"--structure",
     true,
     "free (default) or eight: (t1, psi), (t1 + 180, psi), psi quarter turns; t1 searched",
     "",
     "free",
     {"free", "eight"}},
    {"--tilt-range", true,
     "FROM:TO in degrees, the tilt axis' limits (default 0:360, the whole "
     "circle; 0:90 for t1 of --structure eight)",
     "FROM:TO", "0:360"},
    {"--rotary-range", true, "FROM:TO in degrees, the rotary axis' limits (default 0:360)",
     "FROM:TO", "0:360"},
    {"--grid-step", true, "candidate grid spacing in degrees (default 15)", "DEG", "15"},
    {"--starts", true, "random starts of the exchange (default 8)", "K", "8"},
    {"--seed", true, "random seed of the starts (default 1; same seed, same design)", "S", "1"},
    {"--dwell-s", true,
     "seconds the table holds each position: times the positions in the scheme's order and "
     "reports the alias of a linear bias drift (per 1 ug/s)"},
    {"--move-s", true,
     "seconds the table takes between positions (default 0): with --dwell-s for the drift "
     "alias, with --noise for the total run time"},
    {"--drift",
     true,
     "none (default) or bias: also the sigma with bias_x_dt.. estimated (needs --dwell-s)",
     "none|bias",
     "none",
     {"none", "bias"}},
    {"--order-for-drift", false,
     "find the order of the scheme's positions whose drift alias is smallest (every order up "
     "to 9 positions, else pairwise swaps); -o writes the scheme in that order"},
    {"--format",
     true,
     "text (default: the tables for people), yaml or json (the design file, to stdout; json "
     "also makes -o JSON)",
     "",
     "text",
     {"text", "yaml", "json"}},
    OutFormatFlag(),
    {"-o", true, "write the design YAML (a scheme simulate and calibrate read) to this file",
     "FILE"},
    {"--noise", true,
     "NOISE.yaml (abical noise -o): the dwell per position that meets --target, from the "
     "noise model at the dwell, each axis its own, the position means correlated across "
     "positions by flicker and random walk (docs/noise.md)"},
    {"--target", true,
     "with --noise: the largest sigma per parameter group or parameter, e.g. "
     "bias:5ug,mis:2arcsec,scale:10ppm"},
};

Expected<AngleRange> ParseAngleRange(const std::string& flag, const std::string& s) {
  const size_t colon = s.find(':');
  AngleRange r;
  if (colon == std::string::npos || !ParseDecimal(s.substr(0, colon), &r.from_deg) ||
      !ParseDecimal(s.substr(colon + 1), &r.to_deg)) {
    return InvalidInput(flag + ": expected FROM:TO in degrees (finite decimal numbers), found '" +
                        s + "'");
  }
  if (!std::isfinite(r.from_deg) || !std::isfinite(r.to_deg) ||
      std::abs(r.from_deg) > limits::kMaxSweepAbsDeg ||
      std::abs(r.to_deg) > limits::kMaxSweepAbsDeg) {
    return InvalidInput(flag + ": FROM and TO must be finite and within +-" +
                        FormatDouble(limits::kMaxSweepAbsDeg) + " deg, found '" + s + "'");
  }
  if (!(r.to_deg >= r.from_deg)) return InvalidInput(flag + ": expected FROM <= TO");
  return r;
}

// The model flags over the config.
Expected<DesignModel> ModelFromFlags(const Flags& f, const Config& c) {
  DesignModel m;
  m.turntable = c.model.turntable;
  if (f.Has("--turntable")) {
    auto ids = ParseTurntableList(f.Get("--turntable"));
    if (!ids.ok()) return InvalidInput("--turntable: " + ids.status().message());
    m.turntable = *ids;
  }
  m.nonlinearity = c.model.nonlinearity || f.Has("--nonlinearity");
  auto sigma = f.GetDoubleIn("--sigma", c.noise.sigma, 0.0, limits::kMaxNoiseSigma);
  auto samples =
      f.GetCount("--samples", c.plan.samples_per_position, 1, limits::kMaxSamplesPerPosition);
  auto angle = f.GetDoubleIn("--angle-sigma-arcsec", c.noise.angle_sigma_arcsec, 0.0,
                             limits::kMaxAngleSigmaArcsec);
  for (const Status* s : {&sigma.status(), &samples.status(), &angle.status()})
    if (!s->ok()) return *s;
  m.sigma = *sigma;
  m.samples = *samples;
  m.angle_sigma_arcsec = *angle;
  m.nominal_scale = c.sensor.nominal_scale;
  Status v = m.Validate();
  if (!v.ok()) return v;
  return m;
}

Expected<DesignSearchOptions> SearchFromFlags(const Flags& f) {
  DesignSearchOptions o;
  if (f.Has("--criterion")) {
    auto c = ParseDesignCriterion(f.Get("--criterion"));
    if (!c.ok()) return c.status();
    o.criterion = *c;
  }
  const std::string structure = f.Get("--structure", "free");
  if (structure == "eight") {
    o.structure = DesignStructure::kEight;
    o.num_positions = 8;
    o.tilt = {0.0, 90.0};
  } else if (structure != "free") {
    return InvalidInput("--structure: expected free or eight, found '" + structure + "'");
  }
  if (f.Has("--tilt-range")) {
    auto r = ParseAngleRange("--tilt-range", f.Get("--tilt-range"));
    if (!r.ok()) return r.status();
    o.tilt = *r;
  }
  if (f.Has("--rotary-range")) {
    auto r = ParseAngleRange("--rotary-range", f.Get("--rotary-range"));
    if (!r.ok()) return r.status();
    o.rotary = *r;
  }
  auto step = f.GetDouble("--grid-step", o.grid_step_deg);
  auto starts = f.GetCount("--starts", o.starts, 1, limits::kMaxDesignStarts);
  auto seed = f.GetSeed("--seed", 1);
  auto n = f.GetCount("--positions", o.num_positions, 1, limits::kMaxDesignPositions);
  for (const Status* s : {&step.status(), &starts.status(), &seed.status(), &n.status()})
    if (!s->ok()) return *s;
  o.grid_step_deg = *step;
  o.starts = *starts;
  o.seed = *seed;
  o.num_positions = *n;
  if (*step > 0.0 && *step <= 360.0 && DesignCandidateCount(o) > limits::kMaxDesignCandidates) {
    return InvalidInput("flag '--grid-step': " + f.Get("--grid-step", FormatDouble(*step)) +
                        " deg gives " + FormatDouble(DesignCandidateCount(o)) +
                        " candidates over the tilt and rotary ranges; the limit is " +
                        std::to_string(limits::kMaxDesignCandidates));
  }
  Status v = o.Validate();
  if (!v.ok()) return v;
  return o;
}

std::string RangeText(const AngleRange& r) {
  return "[" + FormatDouble(r.from_deg) + ", " + FormatDouble(r.to_deg) + "]";
}

// Prints the tables, or writes the YAML (to stdout with --format yaml, and
// to -o).
int Emit(const Flags& f, const std::vector<std::string>& inputs, const std::string& table,
         const std::string& yaml) {
  const std::string format = f.Get("--format", "text");
  Expected<std::string> json = std::string();
  if (format == "json" || WantsJson(f)) json = YamlToJson(yaml, "design");
  if (!json.ok()) return Fail("design", json.status());
  if (f.Has("-o")) {
    const bool file_json = WantsJson(f) || (format == "json" && !f.Has("--out-format"));
    Status s = WriteFileAtomic(f.Get("-o"), file_json ? *json : yaml, inputs);
    if (!s.ok()) return Fail("design", s);
  }
  std::cout << (format == "yaml" ? yaml : format == "json" ? *json : table);
  return 0;
}

int RunOptimize(const Flags& f, const Config& c, const std::vector<std::string>& inputs) {
  auto model = ModelFromFlags(f, c);
  if (!model.ok()) return Fail("design", model.status());
  auto search = SearchFromFlags(f);
  if (!search.ok()) return Fail("design", search.status());
  if (f.Has("--smallest") && f.Has("--positions")) {
    return UsageError("design", "--smallest finds N itself: give no --positions", kUsage);
  }
  if (!f.Has("--smallest") && !f.Has("--positions") &&
      search->structure == DesignStructure::kFree) {
    return UsageError("design", "--optimize needs --positions N (or --smallest)", kUsage);
  }
  auto max_n = f.GetCount("--max-positions", 24, 1, limits::kMaxDesignPositions);
  if (!max_n.ok()) return UsageError("design", max_n.status().message(), kUsage);
  ProgressLine progress("design", "starts");  // a terminal only
  search->progress = progress.Callback();
  auto found = f.Has("--smallest") ? SmallestObservableDesign(*model, *search, *max_n)
                                   : OptimizeDesign(*model, *search);
  progress.Done();
  if (!found.ok()) return Fail("design", found.status());
  auto a = AnalyzeDesign(found->scheme.positions, *model, found->log_det);
  if (!a.ok()) return Fail("design", a.status());
  const int n = static_cast<int>(found->scheme.positions.size());

  std::ostringstream t;
  t << "optimal design: criterion " << DesignCriterionName(search->criterion) << ", "
    << (search->structure == DesignStructure::kEight ? "eight structure" : "free positions") << ", "
    << n << " positions (" << found->starts_full_rank << " of " << found->starts_run
    << " starts of full rank)\n";
  if (f.Has("--smallest")) {
    t << "smallest N making all " << a->free.size() << " free parameters observable: " << n << "\n";
  }
  t << "positions [tilt_deg, rotary_deg]:\n";
  char buf[128];
  for (const Position& p : found->scheme.positions) {
    std::snprintf(buf, sizeof(buf), "  [%12.6f, %12.6f]\n", p.tilt_deg, p.rotary_deg);
    t << buf;
  }
  t << FormatDesignAnalysis(*a, *model);

  std::string extra = "design:\n";
  extra += std::string("  criterion: ") + DesignCriterionName(search->criterion) + "\n";
  extra += std::string("  structure: ") +
           (search->structure == DesignStructure::kEight ? "eight" : "free") + "\n";
  extra += "  search: {tilt_range_deg: " + RangeText(search->tilt) +
           ", rotary_range_deg: " + RangeText(search->rotary) +
           ", grid_step_deg: " + FormatDouble(search->grid_step_deg) +
           ", starts: " + std::to_string(search->starts) +
           ", seed: " + std::to_string(search->seed) +
           ", smallest_n: " + (f.Has("--smallest") ? "true" : "false") + "}\n";
  extra += DesignAnalysisYaml(*a, *model, 2);
  return Emit(f, inputs, t.str(), SchemeToYaml(found->scheme, extra));
}

int RunAnalysis(const Flags& f, const Config& c, const Scheme& scheme,
                const std::vector<std::string>& inputs, const std::string& legacy) {
  auto model = ModelFromFlags(f, c);
  if (!model.ok()) return Fail("design", model.status());
  std::optional<double> reference;
  std::string note;
  auto first = AnalyzeDesign(scheme.positions, *model);
  if (!first.ok()) return Fail("design", first.status());
  if (!model->IsLinear12() && first->FullRank()) {
    // No closed form: the reference is the best design the optimiser finds.
    auto search = SearchFromFlags(f);
    if (!search.ok()) return Fail("design", search.status());
    search->structure = DesignStructure::kFree;
    Expected<DesignSearchResult> best = InvalidInput(
        std::to_string(scheme.positions.size()) + " positions are more than the optimiser's " +
        "limit of " + std::to_string(limits::kMaxDesignPositions));
    if (scheme.positions.size() <= static_cast<size_t>(limits::kMaxDesignPositions)) {
      search->num_positions = static_cast<int>(scheme.positions.size());
      ProgressLine progress("design reference", "starts");  // a terminal only
      search->progress = progress.Callback();
      best = OptimizeDesign(*model, *search);
    }
    if (best.ok()) {
      reference = best->log_det;
    } else {
      note = "no D-efficiency reference: " + best.status().message() + "\n";
    }
  }
  auto a = AnalyzeDesign(scheme.positions, *model, reference);
  if (!a.ok()) return Fail("design", a.status());
  if (a->d_efficiency > 1.0) {
    note += "the given design is better than any the optimiser found (D-efficiency > 1)\n";
  }
  const std::string table = legacy + "\n" + FormatDesignAnalysis(*a, *model) + note;
  Scheme named = scheme;
  return Emit(f, inputs, table,
              SchemeToYaml(named, "design:\n" + DesignAnalysisYaml(*a, *model, 2)));
}

// --noise: the shortest dwell per position meeting --target (design_dwell.h).
int RunDwell(const Flags& f, const Config& c, const Scheme& scheme,
             std::vector<std::string> inputs) {
  if (!f.Has("--target")) return UsageError("design", "--noise needs --target", kUsage);
  auto model = ModelFromFlags(f, c);
  if (!model.ok()) return Fail("design", model.status());
  auto targets = ParseSigmaTargets(f.Get("--target"));
  if (!targets.ok()) return UsageError("design", targets.status().message(), kUsage);
  auto move = f.GetDoubleIn("--move-s", 0.0, 0.0, limits::kMaxDurationS);
  if (!move.ok()) return UsageError("design", move.status().message(), kUsage);
  inputs.push_back(f.Get("--noise"));
  if (Status s = CheckOutputs({f.Get("-o")}, {"-o"}, inputs); !s.ok()) return Fail("design", s);
  auto noise = LoadNoiseModelFile(f.Get("--noise"));
  if (!noise.ok()) return Fail("design", noise.status());
  auto d = DesignDwell(scheme.positions, *model, *noise, *targets, *move);
  if (!d.ok()) return Fail("design", d.status());
  const int n = static_cast<int>(scheme.positions.size());
  const std::string table = "scheme " + scheme.name + ": " + std::to_string(n) +
                            " positions, noise model " + f.Get("--noise") + "\n" +
                            FormatDwellDesign(*d, *model, *targets, n, *move);
  const std::string yaml =
      SchemeToYaml(scheme, "design:\n" + DesignAnalysisYaml(d->analysis, *model, 2) +
                               DwellDesignYaml(*d, *targets, *move, 2));
  const int rc = Emit(f, inputs, table, yaml);
  return rc != 0 ? rc : d->reached ? 0 : 1;
}

Expected<std::vector<double>> ParseRange(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ':')) {
    double x = 0.0;
    if (!ParseDecimal(item, &x))
      return InvalidInput("--sweep-tilt '" + s + "': '" + item +
                          "' is not a finite decimal number");
    v.push_back(x);
  }
  if (v.size() != 3 || !(v[2] > 0) || v[1] < v[0]) {
    return InvalidInput("--sweep-tilt: expected FROM:TO:STEP with FROM <= TO and STEP > 0");
  }
  if (Status bad = CheckTiltSweep(v[0], v[1], v[2]); !bad.ok()) {
    return InvalidInput("--sweep-tilt '" + s + "': " + bad.message());
  }
  return v;
}

}  // namespace

int RunDesign(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "Analyses a scheme for a model (rank, condition, predicted sigma, "
                            "D/A/E criteria,\nD-efficiency against the best design of as many "
                            "positions, alias of unmodelled errors),\nor with --optimize finds "
                            "the best positions. See docs/design.md.",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("design", flags.status().message(), kUsage);
  const std::string format = flags->Get("--format", "text");
  if (format != "text" && format != "yaml" && format != "json") {
    return UsageError("design", "--format: expected text, yaml or json, found '" + format + "'",
                      kUsage);
  }
  if (Status s = CheckOutFormat(*flags); !s.ok()) return UsageError("design", s.message(), kUsage);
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
    std::printf("continuous maximum: theta1 = %.6f deg (atan(1/sqrt(2)) = %.6f), |M| = %.6g\n", opt,
                kOptimalTiltDeg, LinearInfoDet12(EightPositionScheme(opt).positions));
    return 0;
  }
  std::vector<std::string> inputs;
  if (!flags->positional().empty()) inputs.push_back(flags->positional()[0]);
  if (const std::string spec = flags->Get("--scheme", c.plan.scheme);
      spec != "eight" && spec != "twelve") {
    inputs.push_back(spec);
  }
  if (Status s = CheckOutputs({flags->Get("-o")}, {"-o"}, inputs); !s.ok()) {
    return Fail("design", s);
  }
  if (flags->Has("--optimize")) {
    if (flags->Has("--scheme") || flags->Has("--tilt")) {
      return UsageError("design", "--optimize finds the positions: give no --scheme or --tilt",
                        kUsage);
    }
    if (DriftDesignRequested(*flags)) {
      return UsageError("design",
                        "--dwell-s, --move-s, --drift and --order-for-drift analyse a given "
                        "scheme: not with --optimize",
                        kUsage);
    }
    return RunOptimize(*flags, c, inputs);
  }
  for (const char* only :
       {"--positions", "--smallest", "--criterion", "--structure", "--max-positions"}) {
    if (flags->Has(only)) {
      return UsageError("design", std::string(only) + " needs --optimize", kUsage);
    }
  }
  auto tilt = flags->GetDoubleIn("--tilt", c.plan.tilt_deg, -limits::kMaxAbsTiltDeg,
                                 limits::kMaxAbsTiltDeg);
  if (!tilt.ok()) return UsageError("design", tilt.status().message(), kUsage);
  auto scheme = ResolveScheme(flags->Get("--scheme", c.plan.scheme), *tilt);
  if (!scheme.ok()) return Fail("design", scheme.status());
  if (flags->Has("--noise")) return RunDwell(*flags, c, *scheme, inputs);
  if (flags->Has("--target")) return UsageError("design", "--target needs --noise", kUsage);
  if (flags->Has("--move-s") && !flags->Has("--dwell-s")) {
    return UsageError("design", "--move-s needs --noise or --dwell-s", kUsage);
  }
  const auto& pos = scheme->positions;
  std::ostringstream legacy;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "scheme %s: %zu positions\n", scheme->name.c_str(), pos.size());
  legacy << buf;
  std::snprintf(buf, sizeof(buf), "|sum h h^T| = %.6g (bound for %zu positions: %.6g)\n",
                LinearInfoDet4(pos), pos.size(), LinearInfoDet4Bound(static_cast<int>(pos.size())));
  legacy << buf;
  std::snprintf(buf, sizeof(buf), "|M| (12-parameter linear model, unit noise) = %.6g\n",
                LinearInfoDet12(pos));
  legacy << buf;
  std::snprintf(buf, sizeof(buf), "D-efficiency = %.6f\n", LinearDEfficiency(pos));
  legacy << buf;
  if (DriftDesignRequested(*flags)) {
    auto model = ModelFromFlags(*flags, c);
    if (!model.ok()) return Fail("design", model.status());
    return RunDesignDrift(*flags, *model, *scheme, legacy.str(),
                          [&](const std::string& table, const std::string& yaml) {
                            return Emit(*flags, inputs, table, yaml);
                          });
  }
  return RunAnalysis(*flags, c, *scheme, inputs, legacy.str());
}

}  // namespace abical::cli
