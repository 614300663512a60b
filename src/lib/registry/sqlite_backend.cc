// The registry's SQLite backend (a file): WAL journal so that readers never
// wait for a writer, a busy timeout so that writers queue instead of failing,
// and BEGIN IMMEDIATE for every write transaction (a deferred one that
// upgrades to a writer can fail with SQLITE_BUSY at once, past the timeout).
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>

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
  Status UseWriteJournal() override;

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

namespace {

// What a path that is there but not a file is, for the refusal.
const char* KindOf(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO (pipe)";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

// "file:" URI of `path` for sqlite3_open_v2 with SQLITE_OPEN_URI: every byte
// but unreserved ones and '/' percent-encoded ('?', '#', '%' in a name stay
// part of it).
std::string FileUri(const std::string& path, const char* query) {
  std::string o = path.empty() || path[0] != '/' ? "file:" : "file://";
  for (unsigned char c : path) {
    if (std::isalnum(c) || c == '/' || c == '-' || c == '_' || c == '.' || c == '~') {
      o += static_cast<char>(c);
    } else {
      char b[4];
      std::snprintf(b, sizeof(b), "%%%02X", c);
      o += b;
    }
  }
  return o + "?" + query;
}

Expected<sqlite3*> OpenHandle(const std::string& path, const std::string& name, int flags) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(name.c_str(), &db, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    sqlite3_close_v2(db);
    return IoError("sqlite://" + path + ": cannot open the registry: " + msg);
  }
  sqlite3_busy_timeout(db, kBusyTimeoutMs);
  // The file may come from anyone: its schema (views, triggers) may call no
  // function with side effects, and nothing can corrupt the file on purpose.
  sqlite3_db_config(db, SQLITE_DBCONFIG_TRUSTED_SCHEMA, 0, nullptr);
  sqlite3_db_config(db, SQLITE_DBCONFIG_DEFENSIVE, 1, nullptr);
  return db;
}

// Read-only: SQLITE_OPEN_READONLY, and on media where the -shm file of a WAL
// database cannot be made (SQLITE_CANTOPEN / SQLITE_READONLY on the first
// read), immutable (nothing can write there) when no -wal file holds pages.
Expected<sqlite3*> OpenReadOnly(const std::string& path) {
  auto db = OpenHandle(path, path, SQLITE_OPEN_READONLY);
  if (!db.ok()) return db;
  const int rc = sqlite3_exec(*db, "SELECT count(*) FROM sqlite_master", nullptr, nullptr, nullptr);
  const int primary = rc & 0xff;
  if (primary != SQLITE_CANTOPEN && primary != SQLITE_READONLY) return db;
  const std::string msg = sqlite3_errmsg(*db);
  sqlite3_close_v2(*db);
  struct stat wal;
  if (::stat((path + "-wal").c_str(), &wal) == 0 && wal.st_size > 0) {
    return IoError("sqlite://" + path + ": cannot read the registry (" + msg + "), and its " +
                   path +
                   "-wal holds changes not yet in the file: open it once where it is writable");
  }
  return OpenHandle(path, FileUri(path, "mode=ro&immutable=1"),
                    SQLITE_OPEN_READONLY | SQLITE_OPEN_URI);
}

// Switching to WAL needs a moment of exclusive access, and SQLite does not
// always wait for it through the busy handler: retry while another process
// holds the file (SQLITE_BUSY / SQLITE_LOCKED only, up to the busy timeout);
// any other error (not a database, read-only file system, disk full) at once.
Status SwitchToWal(sqlite3* db, const std::string& path) {
  for (int waited_ms = 0;; waited_ms += 20) {
    const int rc = sqlite3_exec(db, "PRAGMA journal_mode=WAL", nullptr, nullptr, nullptr);
    if (rc == SQLITE_OK) return Status::Ok();
    const int primary = rc & 0xff;
    if ((primary != SQLITE_BUSY && primary != SQLITE_LOCKED) || waited_ms >= kBusyTimeoutMs)
      return IoError("sqlite://" + path + ": cannot use the registry: " + sqlite3_errmsg(db));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

Status SqliteBackend::UseWriteJournal() { return SwitchToWal(db_, path_); }

Expected<std::unique_ptr<Backend>> OpenSqlite(const std::string& path, bool writable) {
  if (path.empty()) return InvalidInput("registry: an empty SQLite file name");
  struct stat st;
  if (::stat(path.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode)) {
      return InvalidInput("sqlite://" + path + ": is " + KindOf(st.st_mode) +
                          ", not a registry file");
    }
  } else if (!writable) {
    return InvalidInput("sqlite://" + path + ": no registry there (" + std::strerror(errno) +
                        "); `abical registry init` or `abical registry add` creates one");
  }
  auto db = writable ? OpenHandle(path, path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE)
                     : OpenReadOnly(path);
  if (!db.ok()) return db.status();
  auto backend = std::make_unique<SqliteBackend>(*db, path);
  if (Status s = backend->Exec("PRAGMA foreign_keys=ON"); !s.ok()) return s;
  // Every commit reaches the disk before `registry add` says it is stored.
  if (writable) {
    if (Status s = backend->Exec("PRAGMA synchronous=FULL"); !s.ok()) return s;
  }
  return std::unique_ptr<Backend>(std::move(backend));
}

}  // namespace abical::registry
