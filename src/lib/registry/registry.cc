// The calibration registry (registry.h): opening by URL, adding a result in
// one transaction, reading a unit's history, CSV export.
#include "abical/registry.h"

#include <algorithm>
#include <cctype>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>

#include "abical/result.h"
#include "abical/status.h"
#include "ingest/csv_text.h"
#include "registry/backend.h"
#include "util/io_util.h"
#include "util/sha256.h"

namespace abical {

using registry::Backend;
using registry::Row;
using registry::Value;

namespace registry {

int64_t Row::Int(size_t i) const {
  const Value& v = cells.at(i);
  if (std::holds_alternative<int64_t>(v)) return std::get<int64_t>(v);
  if (std::holds_alternative<double>(v)) return static_cast<int64_t>(std::get<double>(v));
  if (std::holds_alternative<std::string>(v))
    return std::strtoll(std::get<std::string>(v).c_str(), nullptr, 10);
  return 0;
}

double Row::Double(size_t i) const {
  const Value& v = cells.at(i);
  if (std::holds_alternative<double>(v)) return std::get<double>(v);
  if (std::holds_alternative<int64_t>(v)) return static_cast<double>(std::get<int64_t>(v));
  if (std::holds_alternative<std::string>(v))
    return std::strtod(std::get<std::string>(v).c_str(), nullptr);
  return 0.0;
}

std::string Row::Text(size_t i) const {
  const Value& v = cells.at(i);
  if (std::holds_alternative<std::string>(v)) return std::get<std::string>(v);
  if (std::holds_alternative<int64_t>(v)) return std::to_string(std::get<int64_t>(v));
  if (std::holds_alternative<double>(v)) return FormatDouble(std::get<double>(v));
  return "";
}

}  // namespace registry

struct Registry::Impl {
  std::unique_ptr<Backend> db;
};

namespace {

// The columns List, History and Previous read, in the order RecordFromRow takes them.
const char kRecordColumns[] =
    "id, serial, run_utc, run_epoch, model, output_unit, nominal_scale, gravity_unit, qa_verdict, "
    "qa_summary, content_sha256, input_hashes, source, added_utc";

RegistryRecord RecordFromRow(const Row& r) {
  RegistryRecord o;
  o.id = r.Int(0);
  o.serial = r.Text(1);
  o.run_utc = r.Text(2);
  o.run_epoch = r.Int(3);
  o.model = r.Text(4);
  o.output_unit = r.Text(5);
  o.nominal_scale = r.Double(6);
  o.gravity_unit = r.Text(7);
  o.qa_verdict = r.Text(8);
  o.qa_summary = r.Text(9);
  o.content_sha256 = r.Text(10);
  o.input_hashes = r.Text(11);
  o.source = r.Text(12);
  o.added_utc = r.Text(13);
  return o;
}

// Why a stored parameter cannot be used ("" when it can): a value or sigma
// that is not finite, a sigma <= 0, or one whose weight 1/sigma^2 (the trend's)
// is not a finite positive number.
std::string StoredParamProblem(const RegistryParam& p) {
  const double w = 1.0 / (p.sigma * p.sigma);
  if (!std::isfinite(p.value) || !std::isfinite(p.sigma) || !(p.sigma > 0.0) || !std::isfinite(w) ||
      !(w > 0.0)) {
    return std::string(ParamName(p.id)) + " = " + FormatDouble(p.value) + " with sigma " +
           FormatDouble(p.sigma) +
           " (a sigma must be finite and > 0, and 1/sigma^2 a finite number > 0)";
  }
  return "";
}

// Why a stored row cannot be used ("" when it can): its result text against
// its SHA-256 and ValidateResult (through the parser), and the indexed
// columns and parameters against that text.
std::string RowProblem(const RegistryRecord& rec, const std::string& text) {
  if (Status s = CheckRegistrySerial(rec.serial, "its serial"); !s.ok()) return s.message();
  if (Sha256Hex(text) != rec.content_sha256)
    return "its result text does not match its content_sha256 (changed in the database)";
  auto parsed = ParseResultYaml(text, "its result text");
  if (!parsed.ok()) return EscapeText(parsed.status().message());
  const CalibrationResult& r = *parsed;
  if (rec.model != r.model || rec.output_unit != r.output_unit ||
      rec.gravity_unit != r.gravity_unit || !(rec.nominal_scale == r.nominal_scale))
    return "its model, units or nominal scale disagree with its result text";
  if (rec.run_utc != FormatUtc(rec.run_epoch)) return "its run_utc and run_epoch disagree";
  if (rec.qa_verdict != "pass" && rec.qa_verdict != "fail")
    return "its qa_verdict is not pass or fail";
  if (rec.parameters.size() != r.estimated.size())
    return "its parameters table holds " + std::to_string(rec.parameters.size()) +
           " parameters, its result text " + std::to_string(r.estimated.size());
  for (const RegistryParam& p : rec.parameters) {
    if (std::string q = StoredParamProblem(p); !q.empty()) return q;
    const bool estimated =
        std::find(r.estimated.begin(), r.estimated.end(), p.id) != r.estimated.end();
    if (!estimated || !(p.value == r.calibration.Get(p.id)) || !(p.sigma == r.Sigma(p.id))) {
      return std::string("its parameters table gives ") + ParamName(p.id) + " = " +
             FormatDouble(p.value) + " +- " + FormatDouble(p.sigma) +
             ", which its result text does not";
    }
  }
  return "";
}

// Reads the row's result text (alone: one at a time) into rec->result_yaml
// and checks the row against it; "" when it holds.
std::string LoadChecked(Backend* db, int64_t text_chars, RegistryRecord* rec) {
  if (text_chars > kMaxWholeFileBytes) {
    return "its result text is " + std::to_string(text_chars) + " characters, over the " +
           std::to_string(kMaxWholeFileBytes >> 20) + " MiB abical reads of a result";
  }
  auto text = db->Query("SELECT result_yaml FROM calibrations WHERE id = ?", {rec->id});
  if (!text.ok()) return EscapeText(text.status().message());
  if (text->size() != 1) return "its result text cannot be read";
  Value& cell = (*text)[0].cells.at(0);
  rec->result_yaml = std::holds_alternative<std::string>(cell)
                         ? std::move(std::get<std::string>(cell))
                         : (*text)[0].Text(0);
  text->clear();
  return RowProblem(*rec, rec->result_yaml);
}

std::string InputHashes(const Provenance& p) {
  std::string o;
  for (const InputFile& f : p.inputs) {
    if (!o.empty()) o += ",";
    o += f.role + ":" + f.sha256;
  }
  return o;
}

std::string DuplicateMessage(const std::string& source, const std::string& sha,
                             const std::vector<Row>& rows) {
  std::string where;
  if (!rows.empty()) {
    where =
        " as calibration " + rows[0].Text(0) + " of serial '" + EscapeText(rows[0].Text(1)) + "'";
  }
  return EscapeText(source) + ": already in the registry" + where + " (the same content, SHA-256 " +
         sha + "): not added again";
}

// Everything Add does inside its transaction.
Expected<RegistryRecord> AddLocked(Backend* db, const RegistryRecord& rec,
                                   const std::vector<RegistryParam>& params,
                                   const RegistryAddOptions& o) {
  auto dup = db->Query("SELECT id, serial FROM calibrations WHERE content_sha256 = ?",
                       {rec.content_sha256});
  if (!dup.ok()) return dup.status();
  if (!dup->empty()) return InvalidInput(DuplicateMessage(o.source, rec.content_sha256, *dup));
  auto ins = db->Query(
      "INSERT INTO calibrations (serial, run_utc, run_epoch, model, output_unit, nominal_scale, "
      "gravity_unit, qa_verdict, qa_summary, content_sha256, input_hashes, source, added_utc, "
      "result_yaml) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) RETURNING id",
      {rec.serial, rec.run_utc, rec.run_epoch, rec.model, rec.output_unit, rec.nominal_scale,
       rec.gravity_unit, rec.qa_verdict, rec.qa_summary, rec.content_sha256, rec.input_hashes,
       rec.source, rec.added_utc, rec.result_yaml});
  if (!ins.ok()) return ins.status();
  if (ins->empty()) return IoError(db->Describe() + ": INSERT returned no id");
  RegistryRecord out = rec;
  out.id = (*ins)[0].Int(0);
  for (const RegistryParam& p : params) {
    auto r =
        db->Query("INSERT INTO parameters (calibration_id, name, value, sigma) VALUES (?, ?, ?, ?)",
                  {out.id, std::string(ParamName(p.id)), p.value, p.sigma});
    if (!r.ok()) return r.status();
  }
  out.parameters = params;
  if (o.before_commit) o.before_commit();
  if (Status s = db->Exec("COMMIT"); !s.ok()) return s;
  return out;
}

}  // namespace

const RegistryParam* RegistryRecord::Find(ParamId id) const {
  for (const RegistryParam& p : parameters) {
    if (p.id == id) return &p;
  }
  return nullptr;
}

Registry::Registry(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Registry::Registry(Registry&&) noexcept = default;
Registry& Registry::operator=(Registry&&) noexcept = default;
Registry::~Registry() = default;

Expected<Registry> Registry::Open(const std::string& url, RegistryAccess access) {
  const bool writable = access == RegistryAccess::kWrite;
  Expected<std::unique_ptr<Backend>> db = InvalidInput("registry: no URL");
  if (url.rfind("postgresql://", 0) == 0 || url.rfind("postgres://", 0) == 0) {
    db = registry::OpenPostgres(url, writable);
  } else if (url.rfind("sqlite://", 0) == 0) {
    db = registry::OpenSqlite(url.substr(9), writable);
  } else if (url.find("://") != std::string::npos) {
    return InvalidInput("registry '" + EscapeText(RedactUrl(url)) +
                        "': unknown kind of URL (a path, sqlite:///path or postgresql://...)");
  } else if (!url.empty()) {
    db = registry::OpenSqlite(url, writable);
  }
  if (!db.ok()) return db.status();
  if (writable) {
    if (Status s = registry::Migrate(db->get()); !s.ok()) return s;
    if (Status s = (*db)->UseWriteJournal(); !s.ok()) return s;
  } else if (Status s = registry::CheckSchema(db->get()); !s.ok()) {
    return s;
  }
  auto impl = std::make_unique<Impl>();
  impl->db = std::move(*db);
  return Registry(std::move(impl));
}

std::string Registry::Describe() const { return impl_->db->Describe(); }
int Registry::SchemaVersion() const { return registry::SchemaVersion(); }

Expected<RegistryRecord> Registry::Add(const std::string& result_text,
                                       const RegistryAddOptions& o) {
  auto parsed = ParseResultYaml(result_text, o.source);
  if (!parsed.ok()) return parsed.status();
  const CalibrationResult& r = *parsed;
  RegistryRecord rec;
  rec.serial = o.serial.empty() ? r.provenance.unit.serial : o.serial;
  if (Status s = CheckRegistrySerial(rec.serial, EscapeText(o.source)); !s.ok()) return s;
  const std::string when = o.run_utc.empty() ? r.provenance.run_utc : o.run_utc;
  if (when.empty()) {
    return InvalidInput(o.source +
                        ": no calibration time: the result has no provenance.run_utc (give --time "
                        "YYYY-MM-DDTHH:MM:SSZ)");
  }
  auto epoch = ParseUtc(when, o.source + ": the calibration time");
  if (!epoch.ok()) return epoch.status();
  rec.run_epoch = *epoch;
  rec.run_utc = FormatUtc(*epoch);
  rec.model = r.model;
  rec.output_unit = r.output_unit;
  rec.nominal_scale = r.nominal_scale;
  rec.gravity_unit = r.gravity_unit;
  const QaVerdict verdict = EvaluateQa(r, o.qa ? *o.qa : QaInputs{});
  rec.qa_verdict = verdict.Passed() ? "pass" : "fail";
  rec.qa_summary = verdict.Summary();
  rec.content_sha256 = Sha256Hex(result_text);
  // Stored as text every backend takes (PostgreSQL refuses bytes that are not UTF-8).
  rec.input_hashes = EscapeText(InputHashes(r.provenance));
  rec.source = EscapeText(o.source);
  rec.added_utc = FormatUtc(static_cast<int64_t>(std::time(nullptr)));
  rec.result_yaml = result_text;
  std::vector<RegistryParam> params;
  for (ParamId id : r.estimated) {
    params.push_back({id, r.calibration.Get(id), r.Sigma(id)});
    if (std::string p = StoredParamProblem(params.back()); !p.empty())
      return InvalidInput(rec.source + ": " + p + ": not a calibration the registry can weigh");
  }

  Backend* db = impl_->db.get();
  if (Status s = db->BeginWrite(); !s.ok()) return s;
  Expected<RegistryRecord> out = AddLocked(db, rec, params, o);
  if (!out.ok()) {
    (void)db->Exec("ROLLBACK");
    // Two writers adding the same result at once: the second meets the UNIQUE column.
    if (out.status().message().rfind(registry::kUniqueViolation, 0) == 0) {
      auto dup = db->Query("SELECT id, serial FROM calibrations WHERE content_sha256 = ?",
                           {rec.content_sha256});
      return InvalidInput(
          DuplicateMessage(o.source, rec.content_sha256, dup.ok() ? *dup : std::vector<Row>{}));
    }
  }
  return out;
}

Expected<std::vector<RegistryRecord>> Registry::List(const std::string& serial) {
  if (!serial.empty()) {
    if (Status s = CheckRegistrySerial(serial, "registry"); !s.ok()) return s;
  }
  const std::string base = std::string("SELECT ") + kRecordColumns + " FROM calibrations";
  auto rows = serial.empty()
                  ? impl_->db->Query(base + " ORDER BY serial, run_epoch, id", {})
                  : impl_->db->Query(base + " WHERE serial = ? ORDER BY run_epoch, id", {serial});
  if (!rows.ok()) return rows.status();
  std::vector<RegistryRecord> out;
  for (const Row& r : *rows) out.push_back(RecordFromRow(r));
  return out;
}

Expected<std::vector<RegistryRecord>> Registry::History(const std::string& serial,
                                                        std::vector<std::string>* skipped) {
  if (Status s = CheckRegistrySerial(serial, "registry"); !s.ok()) return s;
  Backend* db = impl_->db.get();
  auto rows = db->Query(std::string("SELECT ") + kRecordColumns +
                            ", length(result_yaml) FROM calibrations WHERE serial = ? ORDER BY "
                            "run_epoch, id",
                        {serial});
  if (!rows.ok()) return rows.status();
  auto params = db->Query(
      "SELECT p.calibration_id, p.name, p.value, p.sigma FROM parameters p JOIN calibrations c ON "
      "c.id = p.calibration_id WHERE c.serial = ?",
      {serial});
  if (!params.ok()) return params.status();
  std::map<int64_t, std::vector<RegistryParam>> by_id;
  std::map<int64_t, std::string> bad_name;
  for (const Row& p : *params) {
    const auto id = ParamIdFromName(p.Text(1));
    if (!id) {
      bad_name[p.Int(0)] =
          "unknown parameter '" + EscapeText(p.Text(1)) + "' in the parameters table";
      continue;
    }
    by_id[p.Int(0)].push_back({*id, p.Double(2), p.Double(3)});
  }
  std::vector<RegistryRecord> out;
  for (const Row& r : *rows) {
    RegistryRecord rec = RecordFromRow(r);
    auto& ps = by_id[rec.id];
    std::sort(ps.begin(), ps.end(),
              [](const RegistryParam& a, const RegistryParam& b) { return a.id < b.id; });
    rec.parameters = ps;
    std::string problem = bad_name.count(rec.id) ? bad_name[rec.id] : std::string();
    if (problem.empty()) problem = LoadChecked(db, r.Int(14), &rec);
    rec.result_yaml.clear();
    rec.result_yaml.shrink_to_fit();
    if (!problem.empty()) {
      const std::string what = "calibration " + std::to_string(rec.id) + ": " + problem;
      if (skipped == nullptr) return InvalidInput(Describe() + ": " + what);
      skipped->push_back(what);
      continue;
    }
    out.push_back(std::move(rec));
  }
  return out;
}

Expected<std::optional<RegistryRecord>> Registry::Previous(const std::string& serial,
                                                           int64_t before_epoch,
                                                           const std::string& exclude_sha256,
                                                           std::vector<std::string>* skipped) {
  if (Status s = CheckRegistrySerial(serial, "registry"); !s.ok()) return s;
  Backend* db = impl_->db.get();
  auto rows =
      db->Query(std::string("SELECT ") + kRecordColumns +
                    ", length(result_yaml) FROM calibrations WHERE serial = ? AND "
                    "run_epoch < ? AND content_sha256 <> ? ORDER BY run_epoch DESC, id DESC",
                {serial, before_epoch, exclude_sha256});
  if (!rows.ok()) return rows.status();
  for (const Row& r : *rows) {
    RegistryRecord rec = RecordFromRow(r);
    auto params =
        db->Query("SELECT name, value, sigma FROM parameters WHERE calibration_id = ?", {rec.id});
    if (!params.ok()) return params.status();
    std::string problem;
    for (const Row& p : *params) {
      const auto id = ParamIdFromName(p.Text(0));
      if (!id) {
        problem = "unknown parameter '" + EscapeText(p.Text(0)) + "' in the parameters table";
        break;
      }
      rec.parameters.push_back({*id, p.Double(1), p.Double(2)});
    }
    std::sort(rec.parameters.begin(), rec.parameters.end(),
              [](const RegistryParam& a, const RegistryParam& b) { return a.id < b.id; });
    if (problem.empty()) problem = LoadChecked(db, r.Int(14), &rec);
    if (problem.empty()) return std::optional<RegistryRecord>(std::move(rec));
    const std::string what = "calibration " + std::to_string(rec.id) + ": " + problem;
    if (skipped == nullptr) return InvalidInput(Describe() + ": " + what);
    skipped->push_back(what);
  }
  return std::optional<RegistryRecord>();
}

Expected<int64_t> ParseUtc(const std::string& text, const std::string& what) {
  return ParseRfc3339(text, what);  // strict: every field its digits, no sign, no space
}

std::string FormatUtc(int64_t epoch) {
  const std::time_t t = static_cast<std::time_t>(epoch);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof(b), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

std::string FormatUtcDate(double epoch) {
  if (!std::isfinite(epoch) || epoch < 0 || epoch > 253402300799.0) return "-";
  return FormatUtc(static_cast<int64_t>(epoch)).substr(0, 10);
}

namespace {

std::string PercentDecoded(const std::string& s) {
  std::string o;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() + 0 &&
        std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      o += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      o += s[i];
    }
  }
  return o;
}

bool IsPasswordKey(const std::string& key) {
  std::string k = PercentDecoded(key);
  for (char& c : k) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return k.find("password") != std::string::npos;  // password, sslpassword
}

// The password in the user-info part: [begin, end) of `url`, or begin == end.
// The user info runs to the last '@' (more than libpq takes: never less).
void UserInfoPassword(const std::string& url, size_t* begin, size_t* end) {
  *begin = *end = 0;
  const size_t scheme = url.find("://");
  if (scheme == std::string::npos) return;
  const size_t at = url.rfind('@');
  if (at == std::string::npos || at < scheme + 3) return;
  const size_t colon = url.find(':', scheme + 3);
  if (colon == std::string::npos || colon > at) return;
  *begin = colon + 1;
  *end = at;
}

// Every password of `url`: the user-info one and each ?password= value.
std::vector<std::string> Passwords(const std::string& url) {
  std::vector<std::string> out;
  size_t b = 0, e = 0;
  UserInfoPassword(url, &b, &e);
  if (e > b) out.push_back(url.substr(b, e - b));
  const size_t q = url.find('?', e);
  if (q != std::string::npos) {
    for (size_t i = q + 1; i <= url.size();) {
      size_t amp = url.find('&', i);
      if (amp == std::string::npos) amp = url.size();
      const std::string kv = url.substr(i, amp - i);
      const size_t eq = kv.find('=');
      if (eq != std::string::npos && IsPasswordKey(kv.substr(0, eq)) && eq + 1 < kv.size())
        out.push_back(kv.substr(eq + 1));
      i = amp + 1;
    }
  }
  const size_t n = out.size();
  for (size_t i = 0; i < n; ++i) out.push_back(PercentDecoded(out[i]));
  return out;
}

}  // namespace

std::string RedactUrl(const std::string& url) {
  size_t b = 0, e = 0;
  UserInfoPassword(url, &b, &e);
  std::string o = e > b ? url.substr(0, b) + "***" + url.substr(e) : url;
  const size_t q = o.find('?', e > b ? b + 3 : 0);
  if (q == std::string::npos) return o;
  std::string tail;
  for (size_t i = q + 1; i <= o.size();) {
    size_t amp = o.find('&', i);
    if (amp == std::string::npos) amp = o.size();
    std::string kv = o.substr(i, amp - i);
    const size_t eq = kv.find('=');
    if (eq != std::string::npos && IsPasswordKey(kv.substr(0, eq))) kv = kv.substr(0, eq) + "=***";
    tail += (i == q + 1 ? "" : "&") + kv;
    i = amp + 1;
  }
  return o.substr(0, q + 1) + tail;
}

std::string ScrubPassword(const std::string& message, const std::string& url) {
  std::string o = message;
  for (const std::string& pw : Passwords(url)) {
    if (pw.empty() || pw == "***") continue;
    for (size_t at = 0; (at = o.find(pw, at)) != std::string::npos; at += 3)
      o.replace(at, pw.size(), "***");
  }
  return o;
}

std::vector<std::string> RegistryFiles(const std::string& url) {
  std::string path;
  if (url.rfind("sqlite://", 0) == 0) {
    path = url.substr(9);
  } else if (url.find("://") == std::string::npos) {
    path = url;
  }
  if (path.empty()) return {};
  return {path, path + "-wal", path + "-shm", path + "-journal"};
}

Status CheckRegistrySerial(const std::string& serial, const std::string& source) {
  if (serial.empty()) {
    return InvalidInput(source +
                        ": no serial: the result has no provenance.unit.serial (give --serial S)");
  }
  if (serial.size() > 200) return InvalidInput(source + ": the serial is longer than 200 bytes");
  if (!IsValidUtf8(serial)) {
    return InvalidInput(source + ": the serial '" + EscapeText(serial) +
                        "' holds bytes that are not UTF-8");
  }
  if (EscapeText(serial) != serial) {
    return InvalidInput(source + ": the serial '" + EscapeText(serial) +
                        "' holds a control character");
  }
  return Status::Ok();
}

std::string HistoryCsv(const std::vector<RegistryRecord>& history) {
  std::vector<bool> used(kNumParams, false);
  for (const RegistryRecord& r : history) {
    for (const RegistryParam& p : r.parameters) used[Index(p.id)] = true;
  }
  std::string o = "id,serial,run_utc,model,qa_verdict,content_sha256";
  for (ParamId id : AllParams()) {
    if (used[Index(id)]) o += std::string(",") + ParamName(id) + "," + ParamName(id) + "_sigma";
  }
  o += "\n";
  for (const RegistryRecord& r : history) {
    o += std::to_string(r.id) + "," + CsvTextCell(r.serial) + "," + CsvTextCell(r.run_utc) + "," +
         CsvTextCell(r.model) + "," + CsvTextCell(r.qa_verdict) + "," +
         CsvTextCell(r.content_sha256);
    for (ParamId id : AllParams()) {
      if (!used[Index(id)]) continue;
      const RegistryParam* p = r.Find(id);
      o += p ? "," + FormatDouble(p->value) + "," + FormatDouble(p->sigma) : std::string(",,");
    }
    o += "\n";
  }
  return o;
}

}  // namespace abical
