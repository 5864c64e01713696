#pragma once
// A thin RAII layer over the SQLite C API: a connection, a prepared
// statement and a transaction. Every failure throws InputError naming the
// database file and what SQLite said, so a corrupt or foreign file is one
// clear line, never a crash or a silent default.
#include <cstdint>
#include <string>

struct sqlite3;
struct sqlite3_stmt;

namespace multiscope::db::sqlite {

class Connection {
 public:
  enum class Mode { read_write_create, read_only };
  // Opens (or, read_write_create, creates) the file with a busy timeout, so a
  // writer in another process makes us wait instead of failing at once.
  Connection(const std::string& path, Mode mode, int busy_timeout_ms = 5000);
  ~Connection();
  Connection(Connection&& o) noexcept;
  Connection& operator=(Connection&& o) noexcept;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Runs SQL without results (one or several statements).
  void exec(const std::string& sql);
  // The single integer a pragma or query returns (0 when it returns no row).
  int64_t query_int(const std::string& sql) const;

  bool in_transaction() const;
  int64_t last_insert_rowid() const;
  int changes() const;  // rows changed by the last statement
  bool read_only() const { return read_only_; }
  const std::string& path() const { return path_; }
  sqlite3* handle() const { return db_; }

  // Throws the InputError for SQLite result code rc while doing `what`.
  [[noreturn]] void fail(int rc, const std::string& what) const;

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
  bool read_only_ = false;
};

class Statement {
 public:
  Statement(const Connection& c, const std::string& sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Parameters count from 1, as in SQL's ?1, ?2 ...
  Statement& bind(int i, int64_t v);
  Statement& bind(int i, double v);
  Statement& bind_text(int i, const std::string& v);
  Statement& bind_blob(int i, const std::string& bytes);
  Statement& bind_null(int i);

  // Advances to the next row: true when there is one, false when done.
  bool step();
  // Runs a statement that returns no rows.
  void run();
  void reset();

  // Columns count from 0.
  bool is_null(int col) const;
  int64_t int64(int col) const;
  double real(int col) const;
  std::string text(int col) const;
  std::string blob(int col) const;

 private:
  const Connection& c_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
};

// BEGIN IMMEDIATE (the write lock up front, so a busy writer is waited for
// by the busy timeout rather than failing at the first write), or a
// SAVEPOINT when a transaction is already open. Rolls back unless committed.
class Transaction {
 public:
  explicit Transaction(Connection& c);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Connection& c_;
  bool nested_ = false;
  bool done_ = false;
};

// A read transaction (deferred BEGIN): the reads inside it see one snapshot
// of the file even while another connection commits. Nothing when a
// transaction is already open.
class ReadSnapshot {
 public:
  explicit ReadSnapshot(Connection& c);
  ~ReadSnapshot();
  ReadSnapshot(const ReadSnapshot&) = delete;
  ReadSnapshot& operator=(const ReadSnapshot&) = delete;

 private:
  Connection& c_;
  bool own_ = false;
};

}  // namespace multiscope::db::sqlite
