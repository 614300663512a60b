// abical design ... --dwell-s D [--move-s M] [--drift bias] [--order-for-drift]:
// a scheme's time order against a linear bias drift (design_drift.h).
#include <cstdio>
#include <sstream>

#include "abical/design.h"
#include "abical/model.h"
#include "abical/status.h"
#include "cli.h"

namespace abical::cli {
namespace {

std::string Seconds(double v) { return FormatDouble(v); }

// sigma without and with the drift block free, for people.
std::string SigmaCost(const DesignAnalysis& without, const DesignAnalysis& with,
                      const std::string& title) {
  std::ostringstream o;
  char buf[160];
  o << title << "\n";
  std::snprintf(buf, sizeof(buf), "  %-16s %14s %14s %8s\n", "parameter", "sigma no drift",
                "sigma drift", "ratio");
  o << buf;
  for (const ParamSigma& w : with.sigma) {
    double s0 = 0.0;
    for (const ParamSigma& s : without.sigma)
      if (s.id == w.id) s0 = s.sigma_people;
    if (s0 > 0.0) {
      std::snprintf(buf, sizeof(buf), "  %-16s %14.6g %14.6g %8.4f  %s\n", ParamName(w.id), s0,
                    w.sigma_people, w.sigma_people / s0, PeopleUnit(w.id));
    } else {
      std::snprintf(buf, sizeof(buf), "  %-16s %14s %14.6g %8s  %s\n", ParamName(w.id), "-",
                    w.sigma_people, "-", PeopleUnit(w.id));
    }
    o << buf;
  }
  return o.str();
}

std::string SigmaYaml(const DesignAnalysis& a, int indent) {
  std::string o = std::string(indent, ' ') + "sigma_with_drift_people: {";
  for (size_t c = 0; c < a.sigma.size(); ++c) {
    o += (c ? ", " : "") + std::string(ParamName(a.sigma[c].id)) + ": " +
         FormatDouble(a.sigma[c].sigma_people);
  }
  return o + "}\n";
}

}  // namespace

bool DriftDesignRequested(const Flags& f) {
  return f.Has("--dwell-s") || f.Has("--move-s") || f.Has("--drift") || f.Has("--order-for-drift");
}

int RunDesignDrift(const Flags& f, const DesignModel& model, const Scheme& scheme,
                   const std::string& head, const DesignEmit& emit) {
  if (!f.Has("--dwell-s")) {
    return UsageError("design",
                      "--move-s, --drift and --order-for-drift need --dwell-s (seconds at each "
                      "position): the positions' times",
                      "abical design ... --dwell-s S [--move-s S] [--drift none|bias] "
                      "[--order-for-drift]");
  }
  RunTiming timing;
  auto dwell = f.GetDoubleIn("--dwell-s", 0.0, 0.0, limits::kMaxDurationS);
  auto move = f.GetDoubleIn("--move-s", 0.0, 0.0, limits::kMaxDurationS);
  for (const Status* s : {&dwell.status(), &move.status()})
    if (!s->ok()) return Fail("design", *s);
  timing.dwell_s = *dwell;
  timing.move_s = *move;
  if (Status v = timing.Validate(); !v.ok()) return Fail("design", v);
  const std::string drift = f.Get("--drift", "none");
  if (drift != "none" && drift != "bias") {
    return Fail("design", InvalidInput("--drift: expected none or bias, found '" + drift + "'"));
  }
  const std::vector<Position> timed = TimedPositions(scheme.positions, timing);
  auto a = AnalyzeDesign(timed, model);
  if (!a.ok()) return Fail("design", a.status());
  std::ostringstream t;
  t << head << "\n" << FormatDesignAnalysis(*a, model);
  t << "\npositions timed: dwell " << Seconds(timing.dwell_s) << " s, move "
    << Seconds(timing.move_s)
    << " s: position k (from 0) at k (dwell + move) + dwell/2 s, dt about their mean; run "
    << Seconds(scheme.positions.size() * timing.dwell_s +
               (scheme.positions.size() - 1) * timing.move_s)
    << " s\n";
  std::string extra = "design:\n" + DesignAnalysisYaml(*a, model, 2);
  extra += "  drift:   # the time order against a linear bias drift\n    dwell_s: " +
           Seconds(timing.dwell_s) + "\n    move_s: " + Seconds(timing.move_s) + "\n";
  auto given = AnalyzeDriftAlias(timed, model);
  if (!given.ok()) return Fail("design", given.status());
  t << "\n"
    << FormatDriftAlias(*given,
                        "drift alias, given order: bias in each parameter per 1 ug/s of bias "
                        "drift (fit without the drift)");
  std::vector<Position> used = timed;
  Scheme out_scheme = scheme;
  if (f.Has("--order-for-drift")) {
    auto ord = OrderForDrift(scheme, timing, model);
    if (!ord.ok()) return Fail("design", ord.status());
    t << "\nproposed order (" << (ord->exhaustive ? "every order tried" : "pairwise swaps") << ", "
      << ord->orders_tried << " orders evaluated): [tilt_deg, rotary_deg]\n";
    char buf[128];
    for (size_t s = 0; s < ord->scheme.positions.size(); ++s) {
      const Position& p = ord->scheme.positions[s];
      std::snprintf(buf, sizeof(buf), "  %2zu  [%12.6f, %12.6f]   (given #%d)\n", s + 1, p.tilt_deg,
                    p.rotary_deg, ord->order[s] + 1);
      t << buf;
    }
    t << "\n" << FormatDriftAlias(ord->proposed, "drift alias, proposed order");
    extra += "    given:\n" + DriftAliasYaml(ord->given, 6);
    extra += "    proposed:\n" + DriftAliasYaml(ord->proposed, 6);
    extra += std::string("    search: {exhaustive: ") + (ord->exhaustive ? "true" : "false") +
             ", orders_tried: " + std::to_string(ord->orders_tried) + "}\n";
    extra += "    order: [";
    for (size_t s = 0; s < ord->order.size(); ++s)
      extra += (s ? ", " : "") + std::to_string(ord->order[s] + 1);
    extra += "]   # given position numbers (from 1) in the proposed order\n";
    out_scheme = ord->scheme;
    used = TimedPositions(ord->scheme.positions, timing);
  } else {
    extra += "    given:\n" + DriftAliasYaml(*given, 6);
  }
  if (drift == "bias") {
    DesignModel with = model;
    with.drift = true;
    auto ad = AnalyzeDesign(used, with);
    if (!ad.ok()) return Fail("design", ad.status());
    auto a_used = AnalyzeDesign(used, model);
    if (!a_used.ok()) return Fail("design", a_used.status());
    t << "\n"
      << SigmaCost(*a_used, *ad,
                   std::string("predicted sigma with the drift estimated (--drift bias), ") +
                       (f.Has("--order-for-drift") ? "proposed" : "given") + " order");
    if (!ad->unobservable.empty()) {
      t << "  unobservable with the drift:\n";
      for (const std::string& u : ad->unobservable) t << "    " << u << "\n";
    }
    extra += SigmaYaml(*ad, 4);
  }
  return emit(t.str(), SchemeToYaml(out_scheme, extra));
}

}  // namespace abical::cli
