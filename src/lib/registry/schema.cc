// The registry's schema and its migrations: the same tables on SQLite and
// PostgreSQL (only the id column's type differs). Migration N upgrades a
// database at version N - 1; all pending ones run in one transaction with
// the new version, so a database is always at a version, never between two.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <string>
#include <vector>

#include "registry/backend.h"
#include "util/io_util.h"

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

// The tables (and views) of the database, but SQLite's own.
Expected<std::vector<std::string>> Tables(Backend* db) {
  auto rows = db->Query(db->dialect() == Dialect::kSqlite
                            ? "SELECT name FROM sqlite_master WHERE type IN ('table', 'view') "
                              "AND name NOT LIKE 'sqlite\\_%' ESCAPE '\\' ORDER BY name"
                            : "SELECT table_name FROM information_schema.tables WHERE "
                              "table_schema = current_schema() ORDER BY table_name",
                        {});
  if (!rows.ok()) return rows.status();
  std::vector<std::string> names;
  for (const Row& r : *rows) names.push_back(r.Text(0));
  return names;
}

// The schema's version, read as 64 bits: 0 for a database without any table;
// refuses one with tables but not abical's, and a schema_version table that
// does not hold exactly one integer.
Expected<int64_t> ReadVersion(Backend* db) {
  auto tables = Tables(db);
  if (!tables.ok()) return tables.status();
  auto has = [&](const char* t) {
    return std::find(tables->begin(), tables->end(), t) != tables->end();
  };
  if (tables->empty()) return int64_t{0};
  if (!has("schema_version") || !has("calibrations") || !has("parameters")) {
    std::string list;
    for (size_t i = 0; i < tables->size() && i < 5; ++i)
      list += (i ? ", " : "") + Printable((*tables)[i]);
    if (tables->size() > 5) list += ", ...";
    return InvalidInput(db->Describe() + ": not an abical registry (it holds other tables: " +
                        list + "); abical neither reads nor changes it");
  }
  auto rows = db->Query("SELECT version FROM schema_version", {});
  if (!rows.ok()) return rows.status();
  if (rows->size() != 1) {
    return InvalidInput(db->Describe() + ": the registry's schema_version holds " +
                        std::to_string(rows->size()) +
                        " rows, not one: not a registry abical knows");
  }
  const std::string text = (*rows)[0].Text(0);
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE ||
      !std::isdigit(static_cast<unsigned char>(text[0]))) {
    return InvalidInput(db->Describe() + ": the registry's schema version '" + Printable(text) +
                        "' is not a whole number: not a registry abical knows");
  }
  return static_cast<int64_t>(v);
}

Status CheckKnownVersion(Backend* db, int64_t v) {
  if (v > SchemaVersion()) {
    return InvalidInput(db->Describe() + ": the registry's schema is version " + std::to_string(v) +
                        ", newer than this abical knows (" + std::to_string(SchemaVersion()) +
                        "): use a newer abical");
  }
  if (v < 1) {
    return InvalidInput(db->Describe() + ": the registry's schema version " + std::to_string(v) +
                        " is not one abical ever wrote");
  }
  return Status::Ok();
}

Status MigrateLocked(Backend* db) {
  if (db->dialect() == Dialect::kPostgres) {
    // Two stations creating the schema of a fresh database at once: one waits.
    auto lock = db->Query("SELECT pg_advisory_xact_lock(?)", {int64_t{0x61626963}});
    if (!lock.ok()) return lock.status();
  }
  auto v = ReadVersion(db);
  if (!v.ok()) return v.status();
  if (*v != 0) {
    if (Status s = CheckKnownVersion(db, *v); !s.ok()) return s;
  }
  if (*v == SchemaVersion()) return Status::Ok();
  if (*v == 0) {
    if (Status s = db->Exec("CREATE TABLE schema_version (version BIGINT NOT NULL)"); !s.ok())
      return s;
  }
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

Status CheckSchema(Backend* db) {
  auto v = ReadVersion(db);
  if (!v.ok()) return v.status();
  if (*v == 0) {
    return InvalidInput(db->Describe() +
                        ": an empty database, not yet a registry; `abical registry init` or "
                        "`abical registry add` makes it one");
  }
  if (Status s = CheckKnownVersion(db, *v); !s.ok()) return s;
  if (*v != SchemaVersion()) {
    return InvalidInput(db->Describe() + ": the registry's schema is version " +
                        std::to_string(*v) + "; `abical registry init` upgrades it to " +
                        std::to_string(SchemaVersion()));
  }
  return Status::Ok();
}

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
