// The registry's schema and its migrations: the same tables on SQLite and
// PostgreSQL (only the id column's type differs). Migration N upgrades a
// database at version N - 1; all pending ones run in one transaction with
// the new version, so a database is always at a version, never between two.
#include <string>
#include <vector>

#include "registry/backend.h"

namespace abical::registry {
namespace {

struct Migration {
  int version;
  std::vector<std::string> statements;  // "{ID}" is the dialect's auto-increment id type
};

const std::vector<Migration>& Migrations() {
  static const std::vector<Migration> m = {
      {1,
       {"CREATE TABLE calibrations ("
        " id {ID},"
        " serial TEXT NOT NULL,"
        " run_utc TEXT NOT NULL,"
        " run_epoch BIGINT NOT NULL,"
        " model TEXT NOT NULL,"
        " output_unit TEXT NOT NULL,"
        " nominal_scale DOUBLE PRECISION NOT NULL,"
        " gravity_unit TEXT NOT NULL,"
        " qa_verdict TEXT NOT NULL CHECK (qa_verdict IN ('pass', 'fail')),"
        " qa_summary TEXT NOT NULL,"
        " content_sha256 TEXT NOT NULL UNIQUE,"
        " input_hashes TEXT NOT NULL,"
        " source TEXT NOT NULL,"
        " added_utc TEXT NOT NULL,"
        " result_yaml TEXT NOT NULL)",
        "CREATE INDEX calibrations_serial_time ON calibrations (serial, run_epoch)",
        "CREATE TABLE parameters ("
        " calibration_id BIGINT NOT NULL REFERENCES calibrations (id) ON DELETE CASCADE,"
        " name TEXT NOT NULL,"
        " value DOUBLE PRECISION NOT NULL,"
        " sigma DOUBLE PRECISION NOT NULL,"
        " PRIMARY KEY (calibration_id, name))"}},
  };
  return m;
}

std::string ForDialect(std::string sql, Dialect d) {
  const std::string id =
      d == Dialect::kSqlite ? "INTEGER PRIMARY KEY AUTOINCREMENT" : "BIGSERIAL PRIMARY KEY";
  for (size_t at; (at = sql.find("{ID}")) != std::string::npos;) sql.replace(at, 4, id);
  return sql;
}

Expected<int> ReadVersion(Backend* db) {
  auto rows = db->Query("SELECT MAX(version) FROM schema_version", {});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return 0;
  return static_cast<int>((*rows)[0].Int(0));
}

Status MigrateLocked(Backend* db) {
  if (db->dialect() == Dialect::kPostgres) {
    // Two stations creating the schema of a fresh database at once: one waits.
    auto lock = db->Query("SELECT pg_advisory_xact_lock(?)", {int64_t{0x61626963}});
    if (!lock.ok()) return lock.status();
  }
  if (Status s = db->Exec("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)");
      !s.ok())
    return s;
  auto v = ReadVersion(db);
  if (!v.ok()) return v.status();
  if (*v > SchemaVersion()) {
    return InvalidInput(db->Describe() + ": the registry's schema is version " +
                        std::to_string(*v) + ", newer than this abical knows (" +
                        std::to_string(SchemaVersion()) + "): use a newer abical");
  }
  if (*v == SchemaVersion()) return Status::Ok();
  for (const Migration& m : Migrations()) {
    if (m.version <= *v) continue;
    for (const std::string& sql : m.statements) {
      if (Status s = db->Exec(ForDialect(sql, db->dialect())); !s.ok()) return s;
    }
  }
  if (Status s = db->Exec("DELETE FROM schema_version"); !s.ok()) return s;
  auto ins =
      db->Query("INSERT INTO schema_version (version) VALUES (?)", {int64_t{SchemaVersion()}});
  return ins.ok() ? Status::Ok() : ins.status();
}

}  // namespace

int SchemaVersion() { return Migrations().back().version; }

Status Migrate(Backend* db) {
  // The common case, a registry at this version, reads without taking the write lock.
  if (auto v = ReadVersion(db); v.ok() && *v == SchemaVersion()) return Status::Ok();
  if (Status s = db->BeginWrite(); !s.ok()) return s;
  Status s = MigrateLocked(db);
  if (s.ok()) s = db->Exec("COMMIT");
  if (!s.ok()) (void)db->Exec("ROLLBACK");
  return s;
}

}  // namespace abical::registry
