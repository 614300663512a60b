// abical run: the table client, the stream reader and the per-position state
// machine (move, in position, table's position, settle, still, record, check
// the direction, append the hold).
#include "lab/lab_run.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <sstream>

#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/model.h"
#include "lab/run_log.h"
#include "util/io_util.h"
#include "util/sha256.h"

namespace abical::lab {

Status InstrumentError(const std::string& message) {
  return Status(StatusCode::kInstrument, message);
}

// ---- table --------------------------------------------------------------

Status TableClient::Connect() {
  lost_ = false;
  t_.reset();
  auto t = Transport::Open(o_.connect, {}, LineEnding{o_.eol}, o_.timeout_s);
  if (!t.ok()) return InstrumentError("table: " + t.status().message());
  t_ = std::move(*t);
  if (!o_.ack.empty()) ack_ = *Pattern::Compile(o_.ack);
  if (!o_.error.empty()) error_ = *Pattern::Compile(o_.error);
  for (const std::string& c : o_.init) {
    if (Status s = Command(c); !s.ok()) return s;
  }
  return Status::Ok();
}

Status TableClient::Send(const std::string& command) {
  if (!t_) return InstrumentError("table: not connected");
  t_->Discard();  // a late reply to an earlier command is not this one's
  Status s = t_->Write(command + o_.eol, o_.timeout_s);
  if (!s.ok()) {
    lost_ = true;
    return InstrumentError("table: " + s.message() + " (sending '" + Printable(command) + "')");
  }
  return Status::Ok();
}

Expected<std::string> TableClient::Reply(const std::string& command) {
  std::string line;
  switch (t_->ReadLine(o_.timeout_s, &line)) {
    case ReadResult::kLine:
      break;
    case ReadResult::kTimeout:
      return InstrumentError("table: no reply to '" + Printable(command) + "' within " +
                             FormatDouble(o_.timeout_s) + " s (table.timeout_s)");
    case ReadResult::kClosed:
    case ReadResult::kError:
      lost_ = true;
      return InstrumentError("table: " + t_->last_error() + " (after '" + Printable(command) +
                             "')");
    case ReadResult::kTooLong:
      return InstrumentError("table: the reply to '" + Printable(command) + "' is " +
                             t_->last_error().substr(t_->name().size() + 2));
  }
  if (!error_.empty()) {
    if (auto m = error_.Match(line)) {
      const auto msg = m->find("message");
      return InstrumentError("table: error reply to '" + Printable(command) +
                             "': " + Printable(msg != m->end() ? msg->second : line));
    }
  }
  return line;
}

Status TableClient::Command(const std::string& command) {
  if (Status s = Send(command); !s.ok()) return s;
  if (ack_.empty()) return Status::Ok();
  auto reply = Reply(command);
  if (!reply.ok()) return reply.status();
  if (!ack_.Match(*reply))
    return InstrumentError("table: the reply '" + Printable(*reply) + "' to '" +
                           Printable(command) + "' is not an ack (table.ack " +
                           Printable(ack_.text()) + ")");
  return Status::Ok();
}

Expected<std::string> TableClient::Query(const std::string& command) {
  if (Status s = Send(command); !s.ok()) return s;
  return Reply(command);
}

void TableClient::Stop() {
  if (!t_ || o_.stop.empty()) return;
  if (!t_->Write(o_.stop + o_.eol, std::min(o_.timeout_s, 1.0)).ok()) return;
  std::string line;
  if (!o_.ack.empty()) t_->ReadLine(std::min(o_.timeout_s, 1.0), &line);
}

// ---- stream -------------------------------------------------------------

StreamReader::~StreamReader() { Halt(); }

Status StreamReader::Start() {
  Halt();
  quit_ = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    failure_.clear();
    queue_.clear();
  }
  auto t = Transport::Open(o_.connect, o_.exec, LineEnding{"\n"}, o_.timeout_s);
  if (!t.ok()) return InstrumentError("stream: " + t.status().message());
  t_ = std::move(*t);
  header_seen_ = !o_.header;
  if (!o_.header) {
    static const char* kNames[] = {"vx", "vy", "vz", "temp_c", "time_s"};
    field_of_.assign(5, -1);
    for (int k = 0; k < 5; ++k) {
      for (size_t i = 0; i < o_.fields.size(); ++i)
        if (o_.fields[i] == kNames[k]) field_of_[k] = static_cast<int>(i);
    }
  }
  sep_ = o_.separator.empty() ? 0 : o_.separator[0];
  thread_ = std::thread([this] { Loop(); });
  return Status::Ok();
}

void StreamReader::Halt() {
  quit_ = true;
  if (thread_.joinable()) thread_.join();
  t_.reset();
}

void StreamReader::Loop() {
  std::string line;
  while (!quit_) {
    const ReadResult r = t_->ReadLine(0.05, &line);
    if (r == ReadResult::kTimeout) continue;
    if (r != ReadResult::kLine) {
      std::lock_guard<std::mutex> lock(mu_);
      failure_ = "stream: " + t_->last_error();
      return;
    }
    Sample s;
    s.host_s = MonotonicSeconds();
    if (!header_seen_) {
      if (Header(line)) continue;
    }
    if (!Parse(line, &s)) {
      std::lock_guard<std::mutex> lock(mu_);
      if (invalid_++ == 0) first_invalid_ = Printable(line);
      continue;
    }
    std::lock_guard<std::mutex> lock(mu_);
    last_arrival_ = s.host_s;
    queue_.push_back(s);
    // At most a minute of samples at 20 kHz waits for Take (the table moves).
    if (queue_.size() > 1200000) queue_.pop_front();
  }
}

namespace {

char SniffSeparator(const std::string& line) {
  for (char c : {',', ';', '\t'}) {
    if (line.find(c) != std::string::npos) return c;
  }
  return ' ';
}

std::vector<std::string> SplitFields(const std::string& line, char sep) {
  std::vector<std::string> f;
  if (sep == ' ') {
    std::istringstream in(line);
    for (std::string w; in >> w;) f.push_back(w);
    return f;
  }
  size_t start = 0;
  for (;;) {
    const size_t at = line.find(sep, start);
    std::string x = line.substr(start, at == std::string::npos ? std::string::npos : at - start);
    const size_t b = x.find_first_not_of(" \t"), e = x.find_last_not_of(" \t");
    f.push_back(b == std::string::npos ? std::string() : x.substr(b, e - b + 1));
    if (at == std::string::npos) return f;
    start = at + 1;
  }
}

}  // namespace

bool StreamReader::Header(const std::string& line) {
  if (!sep_) sep_ = SniffSeparator(line);
  const std::vector<std::string> names = SplitFields(line, sep_);
  static const char* kNames[] = {"vx", "vy", "vz", "temp_c", "time_s"};
  std::lock_guard<std::mutex> lock(mu_);
  field_of_.assign(5, -1);
  for (int k = 0; k < 5; ++k) {
    std::string want = kNames[k];
    for (const CsvColumnMap& m : columns_.map)
      if (m.target == want) want = m.source;
    for (size_t i = 0; i < names.size(); ++i)
      if (NormalizeCsvHeaderName(names[i]) == NormalizeCsvHeaderName(want))
        field_of_[k] = static_cast<int>(i);
  }
  header_seen_ = field_of_[0] >= 0 && field_of_[1] >= 0 && field_of_[2] >= 0;
  if (!header_seen_ && invalid_++ == 0)
    first_invalid_ = "a header without vx, vy, vz: " + Printable(line);
  return true;
}

bool StreamReader::Parse(const std::string& line, Sample* s) {
  const char sep = sep_ ? sep_ : SniffSeparator(line);
  if (!sep_) sep_ = sep;
  const std::vector<std::string> f = SplitFields(line, sep);
  if (!o_.header && f.size() != o_.fields.size()) return false;
  double x[5];
  for (int k = 0; k < 5; ++k) {
    const int i = field_of_[k];
    if (i < 0) continue;
    if (static_cast<size_t>(i) >= f.size() || !ParseNumber(f[i], &x[k])) return false;
  }
  for (int k = 0; k < 3; ++k) s->v[k] = x[k];
  if (field_of_[3] >= 0) {
    s->temp_c = x[3];
    s->has_temp = true;
  }
  if (field_of_[4] >= 0) {
    s->time_s = x[4];
    s->has_time = true;
  }
  return true;
}

void StreamReader::Take(double since_s, std::vector<Sample>* out) {
  std::lock_guard<std::mutex> lock(mu_);
  while (!queue_.empty()) {
    if (queue_.front().host_s >= since_s) out->push_back(queue_.front());
    queue_.pop_front();
  }
}

std::string StreamReader::first_invalid() const {
  std::lock_guard<std::mutex> lock(mu_);
  return first_invalid_;
}

bool StreamReader::failed(std::string* why) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (failure_.empty()) return false;
  *why = failure_;
  return true;
}

double StreamReader::last_arrival() const {
  std::lock_guard<std::mutex> lock(mu_);
  return last_arrival_;
}

bool StreamReader::has_temp() const {
  std::lock_guard<std::mutex> lock(mu_);
  return field_of_.size() > 3 && field_of_[3] >= 0;
}

}  // namespace abical::lab
