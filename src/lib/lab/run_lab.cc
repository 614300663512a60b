// RunLab (calibrate.h): the plan on the table, one position after another, each
// hold appended to LOG.csv; every failure stops the table and leaves a log
// that --resume continues.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/ingest.h"
#include "lab/lab_run.h"
#include "lab/run_log.h"
#include "util/io_util.h"
#include "util/sha256.h"

namespace abical {
namespace {

using lab::InstrumentError;
using lab::MonotonicSeconds;

std::string Deg(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.4g", v);
  return b;
}

class Runner {
 public:
  Runner(const Config& c, const Scheme& plan, const LabRunRequest& r)
      : c_(c), plan_(plan), r_(r), table_(c.table), stream_(c.stream, c.ingest.columns) {}

  Expected<LabRunSummary> Run();

 private:
  bool Stopped() const { return r_.stop && r_.stop->load(); }
  std::string Where(int k) const {
    const Position& p = plan_.positions[k];
    return "position " + std::to_string(k + 1) + " of " + std::to_string(plan_.positions.size()) +
           " (tilt " + Deg(p.tilt_deg) + ", rotary " + Deg(p.rotary_deg) + ")";
  }
  Status Interrupted(int k) const {
    return InstrumentError("interrupted at " + Where(k) + ": the table was sent '" + c_.table.stop +
                           "'");
  }
  // Sleeps up to `s` seconds in short steps; false when stopped meanwhile.
  bool Wait(double s) const {
    const double end = MonotonicSeconds() + s;
    while (MonotonicSeconds() < end) {
      if (Stopped()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(
          static_cast<int>(std::clamp((end - MonotonicSeconds()) * 1000.0, 1.0, 20.0))));
    }
    return !Stopped();
  }
  Status CheckLimits() const;
  Status Move(int k, double* table_tilt, double* table_rotary, bool* has_table);
  Status Settle(int k);
  Status Record(int k, std::vector<lab::LogRow>* rows);
  Status CheckDirection(int k, const std::vector<lab::LogRow>& rows) const;
  Status CheckClock(int k, const lab::Sample& x, const lab::LogRow* previous);
  Status DoPosition(int k, std::vector<lab::LogRow>* rows);
  Status StreamHealthy(int k, double since, long invalid_at_start);
  void Progress(int k, const std::string& phase, double recorded_s, double sigma);
  Expected<LabRunSummary> DryRun();

  const Config& c_;
  const Scheme& plan_;
  const LabRunRequest& r_;
  lab::TableClient table_;
  lab::StreamReader stream_;
  bool table_reconnected_ = false, stream_reconnected_ = false;
  bool log_temp_ = false;                         // the log has a temp_c column
  double clock_offset_ = NAN, clock_host_ = 0.0;  // stream time_s - host clock, at the first
  double started_ = 0.0;
  int done_this_run_ = 0;
  LabRunSummary summary_;
};

Status Runner::CheckLimits() const {
  const TableOptions& t = c_.table;
  for (size_t k = 0; k < plan_.positions.size(); ++k) {
    const Position& p = plan_.positions[k];
    if (p.tilt_deg < t.tilt_min_deg || p.tilt_deg > t.tilt_max_deg ||
        p.rotary_deg < t.rotary_min_deg || p.rotary_deg > t.rotary_max_deg)
      return InvalidInput(c_.source + ": " + Where(static_cast<int>(k)) +
                          " is outside table.limits (tilt " + Deg(t.tilt_min_deg) + ".." +
                          Deg(t.tilt_max_deg) + ", rotary " + Deg(t.rotary_min_deg) + ".." +
                          Deg(t.rotary_max_deg) + " deg): nothing was moved");
  }
  return Status::Ok();
}

void Runner::Progress(int k, const std::string& phase, double recorded_s, double sigma) {
  if (!r_.progress) return;
  RunProgress p;
  p.position = k + 1;
  p.total = static_cast<int>(plan_.positions.size());
  p.phase = phase;
  p.tilt_deg = plan_.positions[k].tilt_deg;
  p.rotary_deg = plan_.positions[k].rotary_deg;
  p.recorded_s = recorded_s;
  p.dwell_s = c_.run.dwell_s;
  p.sigma = sigma;
  const double per = done_this_run_ > 0 ? (MonotonicSeconds() - started_) / done_this_run_
                                        : c_.run.dwell_s + c_.run.settle_s + 5.0;
  p.eta_s = per * (p.total - k) - (phase == "recording" ? recorded_s : 0.0);
  r_.progress(p);
}

// The move commands, in position, the table's own angles.
Status Runner::Move(int k, double* table_tilt, double* table_rotary, bool* has_table) {
  const TableOptions& t = c_.table;
  Progress(k, "moving", 0, 0);
  lab::TemplateValues v;
  v.numbers = {{"tilt", plan_.positions[k].tilt_deg}, {"rotary", plan_.positions[k].rotary_deg}};
  for (const std::string& m : t.move) {
    auto cmd = lab::FormatTemplate(m, v);
    if (!cmd.ok()) return cmd.status();
    if (Status s = table_.Command(*cmd); !s.ok()) return s;
    if (Stopped()) return Interrupted(k);
  }
  if (!t.in_position_query.empty()) {
    auto arrived = *lab::Pattern::Compile(t.in_position_reply);
    const double end = MonotonicSeconds() + t.in_position_timeout_s;
    for (;;) {
      auto reply = table_.Query(t.in_position_query);
      if (!reply.ok()) return reply.status();
      if (arrived.Match(*reply)) break;
      if (MonotonicSeconds() > end)
        return InstrumentError("table: not in position after " +
                               FormatDouble(t.in_position_timeout_s) + " s (last reply to '" +
                               t.in_position_query + "': '" + Printable(*reply) + "')");
      if (!Wait(t.in_position_poll_s)) return Interrupted(k);
    }
  }
  *has_table = false;
  if (!t.position_query.empty()) {
    auto reply = table_.Query(t.position_query);
    if (!reply.ok()) return reply.status();
    auto m = lab::Pattern::Compile(t.position_reply)->Match(*reply);
    if (!m || !lab::ParseNumber((*m)["tilt"], table_tilt) ||
        !lab::ParseNumber((*m)["rotary"], table_rotary))
      return InstrumentError("table: the reply '" + Printable(*reply) + "' to '" +
                             t.position_query + "' is not a position (table.position.reply " +
                             Printable(t.position_reply) + ")");
    *has_table = true;
  }
  return Status::Ok();
}

Status Runner::StreamHealthy(int k, double since, long invalid_at_start) {
  std::string why;
  if (stream_.failed(&why)) return InstrumentError(why + " at " + Where(k));
  const long bad = stream_.invalid() - invalid_at_start;
  if (bad > c_.stream.skip_invalid)
    return InstrumentError("stream: " + std::to_string(bad) + " lines that do not parse at " +
                           Where(k) + " (more than stream.skip_invalid " +
                           std::to_string(c_.stream.skip_invalid) + "; the first: '" +
                           stream_.first_invalid() + "')");
  const double last = std::max(stream_.last_arrival(), since);
  if (MonotonicSeconds() - last > c_.stream.timeout_s)
    return InstrumentError("stream: no sample for " + FormatDouble(c_.stream.timeout_s) +
                           " s (stream.timeout_s) at " + Where(k));
  return Status::Ok();
}

// After settle_s, until two adjacent windows' means agree within still_factor
// sigma of a window mean (sigma from the windows' own scatter).
Status Runner::Settle(int k) {
  Progress(k, "settling", 0, 0);
  const double start = MonotonicSeconds();
  const long invalid0 = stream_.invalid();
  if (!Wait(c_.run.settle_s)) return Interrupted(k);
  const size_t n =
      std::max<size_t>(4, static_cast<size_t>(c_.run.still_window_s * c_.stream.rate_hz));
  std::vector<lab::Sample> s;
  stream_.Take(MonotonicSeconds(), &s);  // only what comes after settle_s
  s.clear();
  const double from = MonotonicSeconds();
  for (;;) {
    if (Status h = StreamHealthy(k, from, invalid0); !h.ok()) return h;
    stream_.Take(0, &s);
    if (s.size() >= 2 * n) {
      RunningStats a, b;
      for (size_t i = s.size() - 2 * n; i < s.size() - n; ++i)
        a.Add({s[i].v[0], s[i].v[1], s[i].v[2]});
      for (size_t i = s.size() - n; i < s.size(); ++i) b.Add({s[i].v[0], s[i].v[1], s[i].v[2]});
      bool still = true;
      for (int j = 0; j < 3; ++j) {
        const double sd = std::max(a.Stddev()[j], b.Stddev()[j]);
        still &= std::abs(a.mean[j] - b.mean[j]) <=
                 c_.run.still_factor * sd * std::sqrt(2.0 / static_cast<double>(n)) + 1e-300;
      }
      if (still) return Status::Ok();
      s.erase(s.begin(), s.end() - n);
    }
    if (MonotonicSeconds() - start > c_.run.settle_timeout_s)
      return InstrumentError("not still " + FormatDouble(c_.run.settle_timeout_s) +
                             " s (run.settle_timeout_s) after arriving at " + Where(k));
    if (!Wait(0.02)) return Interrupted(k);
  }
}

Status Runner::Record(int k, std::vector<lab::LogRow>* rows) {
  const long want = std::max<long>(2, std::lround(c_.run.dwell_s * c_.stream.rate_hz));
  const double from = MonotonicSeconds();
  const long invalid0 = stream_.invalid();
  RunningStats stats;
  std::vector<lab::Sample> s;
  double last_progress = 0.0;
  while (static_cast<long>(rows->size()) < want) {
    if (Status h = StreamHealthy(k, from, invalid0); !h.ok()) return h;
    s.clear();
    stream_.Take(from, &s);
    for (const lab::Sample& x : s) {
      if (static_cast<long>(rows->size()) >= want) break;
      if (Status j = CheckClock(k, x, rows->empty() ? nullptr : &rows->back()); !j.ok()) return j;
      if (log_temp_ && !x.has_temp)
        return InstrumentError("stream: a sample without temp_c at " + Where(k) + ", but " +
                               r_.log_path + " has a temp_c column");
      lab::LogRow r;
      r.position = k + 1;
      r.tilt_deg = plan_.positions[k].tilt_deg;
      r.rotary_deg = plan_.positions[k].rotary_deg;
      r.time_s = x.has_time ? x.time_s : x.host_s;
      for (int j = 0; j < 3; ++j) r.v[j] = x.v[j];
      r.temp_c = x.temp_c;
      r.has_temp = x.has_temp;
      rows->push_back(r);
      stats.Add({x.v[0], x.v[1], x.v[2]});
    }
    if (MonotonicSeconds() - last_progress > 0.2) {
      last_progress = MonotonicSeconds();
      Progress(k, "recording", static_cast<double>(rows->size()) / c_.stream.rate_hz,
               stats.Stddev().maxCoeff());
    }
    if (static_cast<long>(rows->size()) < want && !Wait(0.01)) return Interrupted(k);
  }
  return Status::Ok();
}

// The stream's own time_s: increasing within a hold, and in step with the
// host's clock over the run (1 s, plus 0.1 % of the time since the first
// sample for a device clock's rate error). A jump either way stops the run.
Status Runner::CheckClock(int k, const lab::Sample& x, const lab::LogRow* previous) {
  if (!x.has_time) return Status::Ok();
  const std::string what =
      " at " + Where(k) + " (a clock jump: the hold is recorded again on --resume)";
  if (previous) {
    const double dt = x.time_s - previous->time_s;
    if (!(dt > 0) || dt > std::max(1.0, 100.0 / c_.stream.rate_hz))
      return InstrumentError("stream: time_s jumped from " + FormatDouble(previous->time_s) +
                             " to " + FormatDouble(x.time_s) + " s" + what);
  }
  const double offset = x.time_s - x.host_s;
  if (std::isnan(clock_offset_)) {
    clock_offset_ = offset;
    clock_host_ = x.host_s;
  }
  const double allowed = 1.0 + 1e-3 * (x.host_s - clock_host_);
  if (std::abs(offset - clock_offset_) > allowed)
    return InstrumentError("stream: time_s " + FormatDouble(x.time_s) + " s is " +
                           FormatDouble(offset - clock_offset_) +
                           " s away from the host's clock since the run began" + what);
  return Status::Ok();
}

Status Runner::CheckDirection(int k, const std::vector<lab::LogRow>& rows) const {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const lab::LogRow& r : rows) mean += Eigen::Vector3d(r.v[0], r.v[1], r.v[2]);
  mean /= static_cast<double>(rows.size());
  const Eigen::Vector3d f =
      SpecificForceBody(Calibration(), plan_.positions[k].tilt_deg, plan_.positions[k].rotary_deg);
  const Eigen::Vector3d d = mean / c_.sensor.nominal_scale;
  const double cosang =
      d.norm() > 0 ? std::clamp(d.normalized().dot(f.normalized()), -1.0, 1.0) : -1.0;
  const double angle = std::acos(cosang) / kDegToRad;
  if (angle > c_.run.direction_tolerance_deg)
    return InstrumentError("the gravity direction measured at " + Where(k) + " is " + Deg(angle) +
                           " deg from the plan's (run.direction_tolerance_deg " +
                           Deg(c_.run.direction_tolerance_deg) +
                           "): a wrong mounting, a wrong sensor.nominal_scale sign, or a table "
                           "that did not move");
  return Status::Ok();
}

// One position; a lost table or stream connection is reconnected once per
// run and the position begun again.
Status Runner::DoPosition(int k, std::vector<lab::LogRow>* rows) {
  for (;;) {
    rows->clear();
    double tt = 0, tr = 0;
    bool has_table = false;
    Status s = Move(k, &tt, &tr, &has_table);
    if (s.ok()) s = Settle(k);
    if (s.ok()) s = Record(k, rows);
    if (s.ok()) {
      for (lab::LogRow& r : *rows) {
        r.table_tilt_deg = tt;
        r.table_rotary_deg = tr;
        r.has_table = has_table;
      }
      return CheckDirection(k, *rows);
    }
    std::string why;
    if (table_.connection_lost() && !table_reconnected_ && !Stopped()) {
      table_reconnected_ = true;
      if (r_.note) r_.note("table connection lost (" + s.message() + "): reconnecting once");
      if (Status c = table_.Connect(); !c.ok()) return c;
      continue;
    }
    if (stream_.failed(&why) && !stream_reconnected_ && !Stopped()) {
      stream_reconnected_ = true;
      if (r_.note) r_.note(why + ": reconnecting once");
      if (Status c = stream_.Start(); !c.ok()) return c;
      continue;
    }
    return s;
  }
}

Expected<LabRunSummary> Runner::DryRun() {
  summary_.sequence.push_back("table " + c_.table.connect + " (connected; init sent)");
  for (size_t k = 0; k < plan_.positions.size(); ++k) {
    lab::TemplateValues v;
    v.numbers = {{"tilt", plan_.positions[k].tilt_deg}, {"rotary", plan_.positions[k].rotary_deg}};
    std::string line = Where(static_cast<int>(k)) + ":";
    for (const std::string& m : c_.table.move) line += " '" + *lab::FormatTemplate(m, v) + "'";
    line += ", settle " + FormatDouble(c_.run.settle_s) + " s, record " +
            FormatDouble(c_.run.dwell_s) + " s";
    summary_.sequence.push_back(line);
  }
  std::vector<lab::Sample> s;
  const double end = MonotonicSeconds() + c_.stream.timeout_s;
  while (s.empty() && MonotonicSeconds() < end && Wait(0.02)) stream_.Take(0, &s);
  std::string why;
  if (s.empty())
    return InstrumentError(stream_.failed(&why) ? why
                                                : "stream: no sample that parses within " +
                                                      FormatDouble(c_.stream.timeout_s) + " s");
  summary_.sequence.push_back("stream " + (c_.stream.connect.empty() ? "exec" : c_.stream.connect) +
                              ": first sample " + FormatDouble(s[0].v[0]) + ", " +
                              FormatDouble(s[0].v[1]) + ", " + FormatDouble(s[0].v[2]));
  return summary_;
}

Expected<LabRunSummary> Runner::Run() {
  if (!c_.table.present()) return InvalidInput(c_.source + ": no table: section (table.connect)");
  if (!c_.stream.present())
    return InvalidInput(c_.source + ": no stream: section (stream.connect or stream.exec)");
  if (Status s = CheckLimits(); !s.ok()) return s;
  summary_.positions = static_cast<int>(plan_.positions.size());
  auto cfg = ReadWholeFile(r_.config_path);
  if (!cfg.ok()) return cfg.status();
  lab::RunIdentity id;
  id.config_sha256 = Sha256Hex(*cfg);
  std::string plan_text;
  for (const abical::Position& p : plan_.positions)
    plan_text += FormatDouble(p.tilt_deg) + " " + FormatDouble(p.rotary_deg) + "\n";
  id.plan_sha256 = Sha256Hex(plan_text);
  id.positions = summary_.positions;
  std::unique_ptr<lab::RunLog> log;
  int completed = 0;
  if (!r_.dry_run && r_.resume) {
    auto opened = lab::RunLog::Resume(r_.log_path, id, c_.ingest.columns, &completed);
    if (!opened.ok()) return opened.status();
    log = std::move(*opened);
    summary_.resumed_at = completed + 1;
    if (completed == summary_.positions) {
      if (r_.note)
        r_.note(r_.log_path + ": all " + std::to_string(completed) + " holds are complete");
      return summary_;
    }
  } else if (!r_.dry_run && ::access(r_.log_path.c_str(), F_OK) == 0) {
    return InvalidInput(r_.log_path + " exists: continue it with --resume, or choose another -o");
  }
  summary_.resumed_at = completed + 1;
  if (Status s = table_.Connect(); !s.ok()) return s;
  if (Status s = stream_.Start(); !s.ok()) return s;
  if (r_.dry_run) {
    auto d = DryRun();
    table_.Stop();
    return d;
  }
  if (!log) {
    // A new log once the stream has said what it carries (temp_c, with a
    // header): nothing is created when the instruments cannot be reached.
    std::vector<lab::Sample> first;
    const double end = MonotonicSeconds() + c_.stream.timeout_s;
    while (first.empty() && MonotonicSeconds() < end && Wait(0.01)) stream_.Take(0, &first);
    std::string why;
    if (first.empty()) {
      table_.Stop();
      return InstrumentError(stream_.failed(&why) ? why
                                                  : "stream: no sample that parses within " +
                                                        FormatDouble(c_.stream.timeout_s) +
                                                        " s (stream.timeout_s); nothing recorded");
    }
    auto created = lab::RunLog::Create(r_.log_path, id, c_.ingest.columns, stream_.has_temp());
    if (!created.ok()) {
      table_.Stop();
      return created.status();
    }
    log = std::move(*created);
  }
  log_temp_ = log->temp();
  Status result = Status::Ok();
  started_ = MonotonicSeconds();
  for (int k = completed; result.ok() && k < summary_.positions; ++k) {
    std::vector<lab::LogRow> rows;
    result = DoPosition(k, &rows);
    if (result.ok()) result = log->AppendHold(k + 1, rows);
    if (!result.ok()) break;
    ++done_this_run_;
    ++summary_.recorded;
    summary_.samples += static_cast<long>(rows.size());
    if (r_.note)
      r_.note("position " + std::to_string(k + 1) + " of " + std::to_string(summary_.positions) +
              " recorded: " + std::to_string(rows.size()) + " samples");
  }
  summary_.skipped_lines = stream_.invalid();
  table_.Stop();
  stream_.Halt();
  if (!result.ok()) {
    return Status(result.code(), result.message() + "\n" + r_.log_path + " holds " +
                                     std::to_string(completed + summary_.recorded) +
                                     " complete holds of " + std::to_string(summary_.positions) +
                                     "; continue with: abical run " + r_.config_path + " -o " +
                                     r_.log_path + " --resume");
  }
  return summary_;
}

}  // namespace

Expected<LabRunSummary> RunLab(const Config& config, const Scheme& plan,
                               const LabRunRequest& request) {
  Runner runner(config, plan, request);
  return runner.Run();
}

}  // namespace abical
