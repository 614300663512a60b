// The registry's PostgreSQL backend (libpq), for labs where several stations
// write to one server. Compiled with libpq only (ABICAL_HAVE_POSTGRES);
// without it, opening a postgresql:// URL says so. Parameters are sent apart
// from the statement (PQexecParams, text format, types inferred by the
// server), never spliced into it.
#include <cstdio>
#include <string>

#include "abical/registry.h"
#include "registry/backend.h"
#include "util/io_util.h"

#ifdef ABICAL_HAVE_POSTGRES
#include <libpq-fe.h>
#endif

namespace abical::registry {

#ifdef ABICAL_HAVE_POSTGRES
namespace {

// "?" placeholders as $1, $2, ... (the registry's SQL has no "?" in a literal).
std::string Numbered(const std::string& sql) {
  std::string out;
  int k = 0;
  for (char c : sql) {
    if (c == '?') {
      out += "$" + std::to_string(++k);
    } else {
      out += c;
    }
  }
  return out;
}

class PostgresBackend final : public Backend {
 public:
  PostgresBackend(PGconn* c, std::string url) : conn_(c), url_(std::move(url)) {}
  ~PostgresBackend() override { PQfinish(conn_); }
  PostgresBackend(const PostgresBackend&) = delete;
  PostgresBackend& operator=(const PostgresBackend&) = delete;

  Dialect dialect() const override { return Dialect::kPostgres; }
  std::string Describe() const override { return RedactUrl(url_); }
  Status Exec(const std::string& sql) override {
    auto r = Query(sql, {});
    return r.ok() ? Status::Ok() : r.status();
  }
  Status BeginWrite() override { return Exec("BEGIN"); }

  Expected<std::vector<Row>> Query(const std::string& sql,
                                   const std::vector<Value>& params) override {
    std::vector<std::string> text(params.size());
    std::vector<const char*> ptrs(params.size(), nullptr);
    for (size_t i = 0; i < params.size(); ++i) {
      const Value& v = params[i];
      if (std::holds_alternative<int64_t>(v)) {
        text[i] = std::to_string(std::get<int64_t>(v));
      } else if (std::holds_alternative<double>(v)) {
        text[i] = FormatDouble(std::get<double>(v));
      } else if (std::holds_alternative<std::string>(v)) {
        text[i] = std::get<std::string>(v);
      } else {
        continue;  // NULL
      }
      ptrs[i] = text[i].c_str();
    }
    PGresult* res = PQexecParams(conn_, Numbered(sql).c_str(), static_cast<int>(params.size()),
                                 nullptr, ptrs.data(), nullptr, nullptr, 0);
    std::unique_ptr<PGresult, void (*)(PGresult*)> guard(res, PQclear);
    const ExecStatusType st = res ? PQresultStatus(res) : PGRES_FATAL_ERROR;
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) {
      const char* state = res ? PQresultErrorField(res, PG_DIAG_SQLSTATE) : nullptr;
      std::string msg = res ? PQresultErrorMessage(res) : PQerrorMessage(conn_);
      while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
      if (state != nullptr && std::string(state) == "23505")
        return InvalidInput(std::string(kUniqueViolation) + msg);
      return IoError(Describe() + ": PostgreSQL: " + ScrubPassword(msg, url_));
    }
    std::vector<Row> rows;
    const int n = PQntuples(res), m = PQnfields(res);
    rows.reserve(n);
    for (int r = 0; r < n; ++r) {
      Row row;
      for (int c = 0; c < m; ++c) {
        if (PQgetisnull(res, r, c)) {
          row.cells.emplace_back(std::monostate{});
        } else {
          row.cells.emplace_back(std::string(PQgetvalue(res, r, c), PQgetlength(res, r, c)));
        }
      }
      rows.push_back(std::move(row));
    }
    return rows;
  }

 private:
  PGconn* conn_;
  std::string url_;
};

// libpq's notices ("relation already exists, skipping") are not for users.
void QuietNotice(void*, const char*) {}

}  // namespace

Expected<std::unique_ptr<Backend>> OpenPostgres(const std::string& url, bool writable) {
  PGconn* c = PQconnectdb(url.c_str());
  if (c == nullptr) return IoError(RedactUrl(url) + ": cannot connect to PostgreSQL");
  if (PQstatus(c) != CONNECTION_OK) {
    std::string msg = PQerrorMessage(c);
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
    PQfinish(c);
    return IoError(RedactUrl(url) + ": cannot connect to PostgreSQL: " + ScrubPassword(msg, url));
  }
  PQsetNoticeProcessor(c, QuietNotice, nullptr);
  auto backend = std::make_unique<PostgresBackend>(c, url);
  // UTC timestamps and shortest round-trip float text, whatever the server's defaults.
  if (Status s = backend->Exec("SET TIME ZONE 'UTC'"); !s.ok()) return s;
  if (Status s = backend->Exec("SET extra_float_digits = 3"); !s.ok()) return s;
  // A read command cannot write, whatever the role may.
  if (!writable) {
    if (Status s = backend->Exec("SET default_transaction_read_only = on"); !s.ok()) return s;
  }
  return std::unique_ptr<Backend>(std::move(backend));
}

#else

Expected<std::unique_ptr<Backend>> OpenPostgres(const std::string& url, bool writable) {
  (void)url;
  (void)writable;
  return InvalidInput(
      "abical was built without PostgreSQL (libpq was not found at build time): use a SQLite "
      "registry (a path or sqlite:///path), or rebuild with libpq-dev installed");
}

#endif

}  // namespace abical::registry
