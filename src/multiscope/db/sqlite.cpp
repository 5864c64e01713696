#include "multiscope/db/sqlite.h"

#include <sqlite3.h>

#include <utility>

#include "multiscope/common/error.h"

namespace multiscope::db::sqlite {

Connection::Connection(const std::string& path, Mode mode, int busy_timeout_ms)
    : path_(path), read_only_(mode == Mode::read_only) {
  const int flags = read_only_ ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  // NOMUTEX: a connection belongs to one thread at a time; no URI parsing of the path.
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError(path + ": cannot open database (" + msg + ")");
  }
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, busy_timeout_ms);
}

Connection::~Connection() { sqlite3_close(db_); }  // statements are closed before (RAII), so this succeeds

Connection::Connection(Connection&& o) noexcept
    : db_(std::exchange(o.db_, nullptr)), path_(std::move(o.path_)), read_only_(o.read_only_) {}

Connection& Connection::operator=(Connection&& o) noexcept {
  if (this != &o) {
    sqlite3_close(db_);
    db_ = std::exchange(o.db_, nullptr);
    path_ = std::move(o.path_);
    read_only_ = o.read_only_;
  }
  return *this;
}

void Connection::fail(int rc, const std::string& what) const {
  const std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
  switch (rc & 0xff) {
    case SQLITE_NOTADB:
      throw InputError(path_ + ": not a parts database (not an SQLite file)");
    case SQLITE_CORRUPT:
      throw InputError(path_ + ": corrupt database file (" + msg + ")");
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      throw RuntimeFailure(path_ + ": database busy: another connection holds its lock (" + what + ")");
    case SQLITE_IOERR:
    case SQLITE_FULL:
      throw RuntimeFailure(path_ + ": " + what + ": " + msg);
    case SQLITE_READONLY:
      throw InputError(path_ + ": database is read-only (" + what + ")");
    default:
      throw InputError(path_ + ": " + what + ": " + msg);
  }
}

void Connection::exec(const std::string& sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
  sqlite3_free(err);  // sqlite3_errmsg still holds the message for fail()
  if (rc != SQLITE_OK) fail(rc, sql.substr(0, sql.find_first_of("\n(")));
}

int64_t Connection::query_int(const std::string& sql) const {
  Statement s(*this, sql);
  return s.step() ? s.int64(0) : 0;
}

bool Connection::in_transaction() const { return sqlite3_get_autocommit(db_) == 0; }
int64_t Connection::last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }
int Connection::changes() const { return sqlite3_changes(db_); }

Statement::Statement(const Connection& c, const std::string& sql) : c_(c), sql_(sql) {
  const int rc = sqlite3_prepare_v2(c.handle(), sql.c_str(), int(sql.size()), &stmt_, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt_);
    stmt_ = nullptr;
    c.fail(rc, "preparing " + sql.substr(0, 40));
  }
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

#define MULTISCOPE_SQLITE_BIND(call)                       \
  do {                                                     \
    const int rc = (call);                                 \
    if (rc != SQLITE_OK) c_.fail(rc, "binding parameter"); \
  } while (0)

Statement& Statement::bind(int i, int64_t v) {
  MULTISCOPE_SQLITE_BIND(sqlite3_bind_int64(stmt_, i, v));
  return *this;
}
Statement& Statement::bind(int i, double v) {
  MULTISCOPE_SQLITE_BIND(sqlite3_bind_double(stmt_, i, v));
  return *this;
}
Statement& Statement::bind_text(int i, const std::string& v) {
  MULTISCOPE_SQLITE_BIND(sqlite3_bind_text(stmt_, i, v.data(), int(v.size()), SQLITE_TRANSIENT));
  return *this;
}
Statement& Statement::bind_blob(int i, const std::string& bytes) {
  MULTISCOPE_SQLITE_BIND(sqlite3_bind_blob(stmt_, i, bytes.data(), int(bytes.size()), SQLITE_TRANSIENT));
  return *this;
}
Statement& Statement::bind_null(int i) {
  MULTISCOPE_SQLITE_BIND(sqlite3_bind_null(stmt_, i));
  return *this;
}
#undef MULTISCOPE_SQLITE_BIND

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  c_.fail(rc, sql_.substr(0, sql_.find_first_of("\n(")));
}

void Statement::run() {
  while (step()) {
  }
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

bool Statement::is_null(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
int64_t Statement::int64(int col) const { return sqlite3_column_int64(stmt_, col); }
double Statement::real(int col) const { return sqlite3_column_double(stmt_, col); }

std::string Statement::text(int col) const {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
  return p ? std::string(p, size_t(sqlite3_column_bytes(stmt_, col))) : std::string();
}

std::string Statement::blob(int col) const {
  const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt_, col));
  return p ? std::string(p, size_t(sqlite3_column_bytes(stmt_, col))) : std::string();
}

Transaction::Transaction(Connection& c) : c_(c), nested_(c.in_transaction()) {
  c_.exec(nested_ ? "SAVEPOINT multiscope_tx" : "BEGIN IMMEDIATE");
}

Transaction::~Transaction() {
  if (done_) return;
  // Undo everything of this transaction; errors here cannot be reported.
  if (nested_)
    sqlite3_exec(c_.handle(), "ROLLBACK TO multiscope_tx; RELEASE multiscope_tx", nullptr, nullptr, nullptr);
  else
    sqlite3_exec(c_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  c_.exec(nested_ ? "RELEASE multiscope_tx" : "COMMIT");
  done_ = true;
}

ReadSnapshot::ReadSnapshot(Connection& c) : c_(c), own_(!c.in_transaction()) {
  if (own_) c_.exec("BEGIN");
}

ReadSnapshot::~ReadSnapshot() {
  if (own_) sqlite3_exec(c_.handle(), "COMMIT", nullptr, nullptr, nullptr);  // ends a read: cannot fail
}

}  // namespace multiscope::db::sqlite
