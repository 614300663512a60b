// The checks of the table:, stream:, run: and instruments options (options.h, calibrate.h).
#include <algorithm>
#include <cmath>

#include "abical/calibrate.h"
#include "lab/line_protocol.h"
#include "lab/transport.h"
#include "util/io_util.h"

namespace abical {
namespace {

Status Problems(const std::vector<std::string>& e) {
  return e.empty() ? Status::Ok() : InvalidInput(JoinLines(e));
}

void Positive(double v, const std::string& key, std::vector<std::string>* e) {
  if (!(v > 0.0) || !std::isfinite(v)) e->push_back(key + " must be a finite number > 0");
}

void Pattern(const std::string& p, const std::string& key, const std::vector<std::string>& groups,
             std::vector<std::string>* e) {
  if (Status s = lab::CheckPattern(p, groups); !s.ok()) e->push_back(key + ": " + s.message());
}

}  // namespace

Status TableOptions::Validate() const {
  std::vector<std::string> e;
  if (Status s = lab::CheckConnectUrl(connect); !s.ok())
    e.push_back("table.connect: " + s.message());
  if (eol.empty() || eol.size() > 4) e.push_back("table.eol must be 1 to 4 bytes, e.g. \"\\r\\n\"");
  Positive(timeout_s, "table.timeout_s", &e);
  Positive(in_position_poll_s, "table.in_position.poll_s", &e);
  Positive(in_position_timeout_s, "table.in_position.timeout_s", &e);
  if (move.empty())
    e.push_back("table.move: at least one command, e.g. [\"MOVE {tilt:.4f},{rotary:.4f}\"]");
  bool tilt = false, rotary = false;
  for (const std::string& m : move) {
    if (Status s = lab::CheckTemplate(m, {"tilt", "rotary"}); !s.ok())
      e.push_back("table.move: " + s.message());
    tilt |= m.find("{tilt") != std::string::npos;
    rotary |= m.find("{rotary") != std::string::npos;
  }
  if (!move.empty() && (!tilt || !rotary))
    e.push_back("table.move: the commands must name both {tilt} and {rotary}");
  for (const std::string& c : init) {
    if (Status s = lab::CheckTemplate(c, {}); !s.ok()) e.push_back("table.init: " + s.message());
  }
  if (!ack.empty()) Pattern(ack, "table.ack", {}, &e);
  if (!error.empty()) Pattern(error, "table.error", {}, &e);
  if (position_query.empty() != position_reply.empty())
    e.push_back("table.position needs both query and reply");
  if (!position_reply.empty())
    Pattern(position_reply, "table.position.reply", {"tilt", "rotary"}, &e);
  if (in_position_query.empty() != in_position_reply.empty())
    e.push_back("table.in_position needs both query and reply");
  if (!in_position_reply.empty()) Pattern(in_position_reply, "table.in_position.reply", {}, &e);
  for (const std::string* c : {&stop, &position_query, &in_position_query}) {
    for (char ch : *c) {
      if (ch == '\n' || ch == '\r')
        e.push_back("table: a command holds an end of line: '" + Printable(*c) + "'");
    }
  }
  return Problems(e);
}

Status StreamOptions::Validate() const {
  std::vector<std::string> e;
  if (!connect.empty() && !exec.empty()) e.push_back("stream: connect or exec, not both");
  if (!connect.empty()) {
    if (Status s = lab::CheckConnectUrl(connect); !s.ok())
      e.push_back("stream.connect: " + s.message());
  }
  if (header && !fields.empty()) e.push_back("stream: fields or header: true, not both");
  if (!header) {
    for (const char* need : {"vx", "vy", "vz"}) {
      if (std::find(fields.begin(), fields.end(), need) == fields.end())
        e.push_back(std::string("stream.fields must name ") + need + " (or header: true)");
    }
  }
  for (size_t i = 0; i < fields.size(); ++i) {
    const std::string& f = fields[i];
    if (f != "-" && f != "vx" && f != "vy" && f != "vz" && f != "temp_c" && f != "time_s")
      e.push_back("stream.fields: unknown field '" + Printable(f) +
                  "' (vx, vy, vz, temp_c, time_s or -)");
    else if (f != "-" && std::count(fields.begin(), fields.end(), f) > 1 &&
             std::find(fields.begin(), fields.end(), f) - fields.begin() == static_cast<long>(i))
      e.push_back("stream.fields: '" + f + "' twice");
  }
  if (!separator.empty() && separator != "," && separator != ";" && separator != "\t" &&
      separator != " ")
    e.push_back("stream.separator must be \",\", \";\", \"\\t\" or \" \"");
  Positive(rate_hz, "stream.rate_hz", &e);
  Positive(timeout_s, "stream.timeout_s", &e);
  if (skip_invalid < 0) e.push_back("stream.skip_invalid must be >= 0");
  return Problems(e);
}

Status RunOptions::Validate() const {
  std::vector<std::string> e;
  if (!(settle_s >= 0.0) || !std::isfinite(settle_s)) e.push_back("run.settle_s must be >= 0");
  Positive(settle_timeout_s, "run.settle_timeout_s", &e);
  Positive(still_window_s, "run.still_window_s", &e);
  Positive(still_factor, "run.still_factor", &e);
  Positive(dwell_s, "run.dwell_s", &e);
  if (!(direction_tolerance_deg > 0.0 && direction_tolerance_deg <= 180.0))
    e.push_back("run.direction_tolerance_deg must be in (0, 180]");
  return Problems(e);
}

Status InstrumentsOptions::Validate() const {
  std::vector<std::string> e;
  if (!(sigma >= 0.0) || !std::isfinite(sigma)) e.push_back("--sigma must be >= 0");
  Positive(rate_hz, "--rate", &e);
  Positive(slew_deg_s, "--slew", &e);
  if (!(settle_s >= 0.0)) e.push_back("--settle must be >= 0");
  if (!(temp_noise_c >= 0.0)) e.push_back("--temp-noise must be >= 0");
  if (rate_hz > 20000) e.push_back("--rate must be <= 20000 Hz");
  return Problems(e);
}

}  // namespace abical
