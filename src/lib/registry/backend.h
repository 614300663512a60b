// Private to the library: the two database backends of the calibration
// registry (registry.h) behind one small interface. Every statement with data
// in it is parameterised ("?" placeholders, numbered $1.. for PostgreSQL):
// no SQL is ever built from a string of user data. The SQL text itself is
// the registry's own (schema.cc, registry.cc).
#ifndef ABICAL_SRC_LIB_REGISTRY_BACKEND_H_
#define ABICAL_SRC_LIB_REGISTRY_BACKEND_H_

#include <cstdint>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "abical/status.h"

namespace abical::registry {

// A bound parameter or a column value.
using Value = std::variant<std::monostate, int64_t, double, std::string>;

struct Row {
  std::vector<Value> cells;
  // Typed reads: a text cell is parsed (PostgreSQL returns text), NULL reads
  // as 0 / "".
  int64_t Int(size_t i) const;
  double Double(size_t i) const;
  std::string Text(size_t i) const;
};

enum class Dialect { kSqlite, kPostgres };

// What a statement failed on, beyond the message: a UNIQUE constraint (the
// same result added twice by two writers at once) is told apart.
constexpr const char* kUniqueViolation = "unique violation: ";

class Backend {
 public:
  virtual ~Backend() = default;
  virtual Dialect dialect() const = 0;
  // A statement without parameters (BEGIN, COMMIT, DDL).
  virtual Status Exec(const std::string& sql) = 0;
  // A parameterised statement; the rows it returns (none for most writes).
  virtual Expected<std::vector<Row>> Query(const std::string& sql,
                                           const std::vector<Value>& params) = 0;
  // Starts a write transaction that holds the write lock from its start
  // (SQLite: BEGIN IMMEDIATE, waiting up to the busy timeout; PostgreSQL:
  // BEGIN).
  virtual Status BeginWrite() = 0;
  // Where the database is, for messages ("sqlite:///x.sqlite").
  virtual std::string Describe() const = 0;
  // For writers, once the schema is known to be abical's: SQLite switches the
  // file to the WAL journal (never done to a database abical refuses).
  virtual Status UseWriteJournal() { return Status::Ok(); }
};

// `path` a file name. `writable`: opened read-write, created when absent;
// UseWriteJournal switches it to the WAL journal (retrying only while another
// process holds the file: SQLITE_BUSY / SQLITE_LOCKED). Otherwise opened read-only
// (SQLITE_OPEN_READONLY): the file must exist and be a regular file; on
// read-only media (no -shm beside it can be made) it is opened immutable.
// 30 s busy timeout, foreign keys on.
Expected<std::unique_ptr<Backend>> OpenSqlite(const std::string& path, bool writable);
// `url` a libpq connection URI (postgresql://...); "abical was built without
// PostgreSQL" when libpq was not found at build time. Not `writable`: the
// session's transactions are read-only (default_transaction_read_only).
Expected<std::unique_ptr<Backend>> OpenPostgres(const std::string& url, bool writable = true);

// Creates or upgrades the schema: schema_version and the migrations after
// the recorded version, in one transaction (the version written in it). A
// database is created only when it holds no table at all; one with tables but
// not abical's schema is refused, as is a version newer than this abical knows.
Status Migrate(Backend* db);
// For read-only use: refuses (naming the database) one without abical's
// schema, an empty one, and a schema_version that is not exactly one integer
// equal to SchemaVersion() (read as 64 bits, never narrowed).
Status CheckSchema(Backend* db);
int SchemaVersion();  // the newest migration's number

}  // namespace abical::registry

#endif  // ABICAL_SRC_LIB_REGISTRY_BACKEND_H_
