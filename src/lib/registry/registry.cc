// The calibration registry (registry.h): opening by URL, adding a result in
// one transaction, reading a unit's history, CSV export.
#include "abical/registry.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>

#include "abical/result.h"
#include "abical/result_io.h"
#include "internal/csv_text.h"
#include "internal/io_util.h"
#include "internal/sha256.h"
#include "internal/strict_parse.h"
#include "registry/backend.h"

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
  if (r.cells.size() > 14) o.result_yaml = r.Text(14);
  return o;
}

// A serial is text for people: refused when empty, longer than 200 bytes or
// holding control characters (it is printed, exported and put in pages).
Status CheckSerial(const std::string& serial, const std::string& source) {
  if (serial.empty()) {
    return InvalidInput(source +
                        ": no serial: the result has no provenance.unit.serial (give --serial S)");
  }
  if (serial.size() > 200) return InvalidInput(source + ": the serial is longer than 200 bytes");
  for (unsigned char c : serial) {
    if (c < 0x20 || c == 0x7f)
      return InvalidInput(source + ": the serial holds a control character");
  }
  return Status::Ok();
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
    where = " as calibration " + rows[0].Text(0) + " of serial '" + rows[0].Text(1) + "'";
  }
  return source + ": already in the registry" + where + " (the same content, SHA-256 " + sha +
         "): not added again";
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

Expected<Registry> Registry::Open(const std::string& url) {
  Expected<std::unique_ptr<Backend>> db = InvalidInput("registry: no URL");
  if (url.rfind("postgresql://", 0) == 0 || url.rfind("postgres://", 0) == 0) {
    db = registry::OpenPostgres(url);
  } else if (url.rfind("sqlite://", 0) == 0) {
    db = registry::OpenSqlite(url.substr(9));
  } else if (url.find("://") != std::string::npos) {
    return InvalidInput("registry '" + url +
                        "': unknown kind of URL (a path, sqlite:///path or postgresql://...)");
  } else {
    db = registry::OpenSqlite(url);
  }
  if (!db.ok()) return db.status();
  if (Status s = registry::Migrate(db->get()); !s.ok()) return s;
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
  if (Status s = CheckSerial(rec.serial, o.source); !s.ok()) return s;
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
  rec.input_hashes = InputHashes(r.provenance);
  rec.source = o.source;
  rec.added_utc = FormatUtc(static_cast<int64_t>(std::time(nullptr)));
  rec.result_yaml = result_text;
  std::vector<RegistryParam> params;
  for (ParamId id : r.estimated) params.push_back({id, r.calibration.Get(id), r.Sigma(id)});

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
  const std::string base = std::string("SELECT ") + kRecordColumns + " FROM calibrations";
  auto rows = serial.empty()
                  ? impl_->db->Query(base + " ORDER BY serial, run_epoch, id", {})
                  : impl_->db->Query(base + " WHERE serial = ? ORDER BY run_epoch, id", {serial});
  if (!rows.ok()) return rows.status();
  std::vector<RegistryRecord> out;
  for (const Row& r : *rows) out.push_back(RecordFromRow(r));
  return out;
}

Expected<std::vector<RegistryRecord>> Registry::History(const std::string& serial) {
  auto rows = impl_->db->Query(std::string("SELECT ") + kRecordColumns +
                                   ", result_yaml FROM calibrations WHERE serial = ? ORDER BY "
                                   "run_epoch, id",
                               {serial});
  if (!rows.ok()) return rows.status();
  auto params = impl_->db->Query(
      "SELECT p.calibration_id, p.name, p.value, p.sigma FROM parameters p JOIN calibrations c ON "
      "c.id = p.calibration_id WHERE c.serial = ?",
      {serial});
  if (!params.ok()) return params.status();
  std::map<int64_t, std::vector<RegistryParam>> by_id;
  for (const Row& p : *params) {
    const auto id = ParamIdFromName(p.Text(1));
    if (!id) {
      return InvalidInput(Describe() + ": calibration " + p.Text(0) + ": unknown parameter '" +
                          p.Text(1) + "'");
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
    out.push_back(std::move(rec));
  }
  return out;
}

Expected<std::optional<RegistryRecord>> Registry::Previous(const std::string& serial,
                                                           int64_t before_epoch,
                                                           const std::string& exclude_sha256) {
  auto h = History(serial);
  if (!h.ok()) return h.status();
  std::optional<RegistryRecord> best;
  for (RegistryRecord& r : *h) {
    if (r.run_epoch < before_epoch && r.content_sha256 != exclude_sha256) best = std::move(r);
  }
  return best;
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
