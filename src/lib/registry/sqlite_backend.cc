// The registry's SQLite backend (a file): WAL journal so that readers never
// wait for a writer, a busy timeout so that writers queue instead of failing,
// and BEGIN IMMEDIATE for every write transaction (a deferred one that
// upgrades to a writer can fail with SQLITE_BUSY at once, past the timeout).
#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "registry/backend.h"

namespace abical::registry {
namespace {

constexpr int kBusyTimeoutMs = 30000;

class SqliteBackend final : public Backend {
 public:
  SqliteBackend(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  ~SqliteBackend() override { sqlite3_close_v2(db_); }
  SqliteBackend(const SqliteBackend&) = delete;
  SqliteBackend& operator=(const SqliteBackend&) = delete;

  Dialect dialect() const override { return Dialect::kSqlite; }
  std::string Describe() const override { return "sqlite://" + path_; }

  Status Exec(const std::string& sql) override {
    auto r = Query(sql, {});
    return r.ok() ? Status::Ok() : r.status();
  }

  Status BeginWrite() override { return Exec("BEGIN IMMEDIATE"); }

  Expected<std::vector<Row>> Query(const std::string& sql,
                                   const std::vector<Value>& params) override {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr) != SQLITE_OK)
      return Error("prepare");
    std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)> guard(st, sqlite3_finalize);
    for (size_t i = 0; i < params.size(); ++i) {
      const int k = static_cast<int>(i) + 1;
      const Value& v = params[i];
      int rc = SQLITE_OK;
      if (std::holds_alternative<int64_t>(v)) {
        rc = sqlite3_bind_int64(st, k, std::get<int64_t>(v));
      } else if (std::holds_alternative<double>(v)) {
        rc = sqlite3_bind_double(st, k, std::get<double>(v));
      } else if (std::holds_alternative<std::string>(v)) {
        const std::string& s = std::get<std::string>(v);
        rc = sqlite3_bind_text64(st, k, s.data(), s.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
      } else {
        rc = sqlite3_bind_null(st, k);
      }
      if (rc != SQLITE_OK) return Error("bind");
    }
    std::vector<Row> rows;
    for (;;) {
      const int rc = sqlite3_step(st);
      if (rc == SQLITE_DONE) break;
      if (rc != SQLITE_ROW) return Error("step");
      Row row;
      const int n = sqlite3_column_count(st);
      for (int c = 0; c < n; ++c) {
        switch (sqlite3_column_type(st, c)) {
          case SQLITE_INTEGER:
            row.cells.emplace_back(static_cast<int64_t>(sqlite3_column_int64(st, c)));
            break;
          case SQLITE_FLOAT:
            row.cells.emplace_back(sqlite3_column_double(st, c));
            break;
          case SQLITE_NULL:
            row.cells.emplace_back(std::monostate{});
            break;
          default: {
            const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(st, c));
            row.cells.emplace_back(std::string(t ? t : "", sqlite3_column_bytes(st, c)));
          }
        }
      }
      rows.push_back(std::move(row));
    }
    return rows;
  }

 private:
  Status Error(const char* what) const {
    const int ext = sqlite3_extended_errcode(db_);
    const std::string msg = sqlite3_errmsg(db_);
    if (ext == SQLITE_CONSTRAINT_UNIQUE || ext == SQLITE_CONSTRAINT_PRIMARYKEY)
      return InvalidInput(std::string(kUniqueViolation) + msg);
    return IoError(Describe() + ": SQLite " + what + " failed: " + msg);
  }

  sqlite3* db_;
  std::string path_;
};

}  // namespace

Expected<std::unique_ptr<Backend>> OpenSqlite(const std::string& path) {
  if (path.empty()) return InvalidInput("registry: an empty SQLite file name");
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(
      path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    sqlite3_close_v2(db);
    return IoError("sqlite://" + path + ": cannot open the registry: " + msg);
  }
  sqlite3_busy_timeout(db, kBusyTimeoutMs);
  auto backend = std::make_unique<SqliteBackend>(db, path);
  // Switching to WAL needs a moment of exclusive access, and SQLite does not
  // always wait for it through the busy handler: retry while another process
  // holds the file (up to the busy timeout).
  Status wal;
  for (int waited_ms = 0;; waited_ms += 20) {
    auto r = backend->Query("PRAGMA journal_mode=WAL", {});
    if (r.ok()) {
      wal = Status::Ok();
      break;
    }
    wal = r.status();
    if (waited_ms >= kBusyTimeoutMs) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!wal.ok()) return wal;
  if (Status s = backend->Exec("PRAGMA foreign_keys=ON"); !s.ok()) return s;
  // Every commit reaches the disk before `registry add` says it is stored.
  if (Status s = backend->Exec("PRAGMA synchronous=FULL"); !s.ok()) return s;
  return std::unique_ptr<Backend>(std::move(backend));
}

}  // namespace abical::registry
