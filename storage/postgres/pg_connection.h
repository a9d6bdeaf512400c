// RAII wrappers over libpq (PostgreSQL's C client): the only place that closes connections,
// clears results and rolls back transactions for the PostgreSQL backend.
//
// PgConnection owns one PGconn. PgResult owns one PGresult. PgParams collects bound parameters
// for one statement: every value is sent separately from the SQL text (PQexecParams), in
// binary format, so user input never becomes SQL. Bytea/Text keep a view of the caller's
// bytes (a 50 MB source is not copied); the viewed bytes must outlive the Exec call. Results
// are always requested in binary format: integers and float8 arrive as big-endian bits (a
// double comes back bit for bit), text and bytea as raw bytes.
//
// PgTransaction begins on construction (BEGIN or the given variant) and rolls back on
// destruction unless Commit() succeeded.
//
// None of these is thread-safe: one connection is used by one thread at a time (the
// repository's pool hands them out under a mutex).
//
// Errors: PgStatus maps SQLSTATE once: class 23 (integrity constraint) -> kInvalidArgument,
// except 23505 unique_violation -> kAlreadyExists; 40001 serialization_failure, 40P01
// deadlock, class 08 (connection), 53 (insufficient resources: disk full, too many
// connections), 57 (operator intervention: shutdown), 25006 read_only_sql_transaction and a
// lost connection -> kUnavailable; class 22 (data exception) -> kInvalidArgument; anything
// else -> kInternal. The SQLSTATE is kept on the result for callers that retry.
#pragma once

#include <libpq-fe.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/mapped_file.h"
#include "engine/status.h"

namespace motiondb {

// The Status for a failed statement or connection (res may be null: then conn's message).
Status PgStatus(const PGresult* res, PGconn* conn, std::string_view what);

class PgRow;

class PgResult {
 public:
  PgResult() = default;
  explicit PgResult(PGresult* res) : res_(res) {}
  PgResult(PgResult&& other) noexcept : res_(other.res_) { other.res_ = nullptr; }
  PgResult& operator=(PgResult&& other) noexcept;
  PgResult(const PgResult&) = delete;
  PgResult& operator=(const PgResult&) = delete;
  ~PgResult();

  const PGresult* get() const { return res_; }
  int rows() const { return res_ ? PQntuples(res_) : 0; }
  bool IsNull(int row, int col) const { return PQgetisnull(res_, row, col) != 0; }
  // Raw bytes of a text or bytea column (binary result format: no escaping).
  std::string_view Bytes(int row, int col) const {
    return {PQgetvalue(res_, row, col), static_cast<std::size_t>(PQgetlength(res_, row, col))};
  }
  std::string String(int row, int col) const { return std::string(Bytes(row, col)); }
  // An int2/int4/int8 column (0 for NULL).
  std::int64_t Int(int row, int col) const;
  // A float8 column, bit for bit (0 for NULL).
  double Double(int row, int col) const;
  // Rows affected by INSERT/UPDATE/DELETE (PQcmdTuples).
  std::int64_t Affected() const;
  // Row `row` as a PgRow (valid while this result is).
  PgRow Row(int row) const;

 private:
  PGresult* res_ = nullptr;
};

// One row of a PgResult, read through the accessors storage/row_codec.h expects.
class PgRow {
 public:
  PgRow(const PgResult& result, int row) : result_(result), row_(row) {}
  std::string_view Text(int col) const { return result_.Bytes(row_, col); }
  std::int64_t Int(int col) const { return result_.Int(row_, col); }
  double Double(int col) const { return result_.Double(row_, col); }
  bool IsNull(int col) const { return result_.IsNull(row_, col); }

 private:
  const PgResult& result_;
  int row_;
};

inline PgRow PgResult::Row(int row) const { return PgRow(*this, row); }

// Bound parameters of one statement, numbered $1, $2, ... in the order added.
class PgParams {
 public:
  PgParams& Text(std::string_view v);  // text: must be valid in the database encoding (ASCII)
  PgParams& Bytea(std::string_view v);
  PgParams& Int2(std::int16_t v);
  PgParams& Int4(std::int32_t v);
  PgParams& Int8(std::int64_t v);
  PgParams& Float8(double v);
  PgParams& Null();  // a NULL of the type the server infers
  // A text[] (sent in text format, each element quoted).
  PgParams& TextArray(const std::vector<std::string>& values);

 private:
  friend class PgConnection;
  struct Param {
    unsigned oid = 0;
    std::string owned;           // numbers and arrays
    const char* view = nullptr;  // Text/Bytea: the caller's bytes
    int length = 0;
    int format = 1;  // 1 binary, 0 text
    bool null = false;
    // The value's bytes as sent (never a null pointer for a value that is not NULL).
    std::string_view bytes() const {
      return view ? std::string_view(view, static_cast<std::size_t>(length))
                  : std::string_view(owned);
    }
  };
  // A Text/Bytea viewing `v`, and a number of `n` big-endian bytes.
  PgParams& View(unsigned oid, std::string_view v);
  PgParams& Fixed(unsigned oid, std::uint64_t bits, int n);
  std::vector<Param> params_;
};

class PgConnection {
 public:
  // Connects with a libpq connection string or URI ("postgresql://..."). Server notices are
  // dropped (they would go to stderr). kUnavailable if the server cannot be reached.
  static Result<PgConnection> Connect(const std::string& conninfo);

  PgConnection() = default;
  PgConnection(PgConnection&& other) noexcept
      : conn_(std::exchange(other.conn_, nullptr)),
        last_sqlstate_(std::move(other.last_sqlstate_)),
        large_io_(std::exchange(other.large_io_, false)) {}
  PgConnection& operator=(PgConnection&& other) noexcept;
  PgConnection(const PgConnection&) = delete;
  PgConnection& operator=(const PgConnection&) = delete;
  ~PgConnection();

  PGconn* get() const { return conn_; }
  // One statement with bound parameters; binary results. A failed statement is an error
  // Status; its SQLSTATE is in last_sqlstate().
  Result<PgResult> Exec(std::string_view sql, const PgParams& params = PgParams());
  // One row through COPY ... FROM STDIN (FORMAT binary): `copy_sql` names the table and its
  // columns, `row` their values in order, each of its column's exact type (COPY does not cast:
  // a smallint column takes Int2) and in binary format (no TextArray). The
  // values are sent in pieces of kCopyPieceBytes, so libpq buffers a piece instead of the whole
  // row: an upload's 400 MB source is not copied into a 400 MB Bind message as with Exec.
  // Values inside `sent_from` (a spooled source) have their pages given back as they are sent.
  Status CopyRow(const char* copy_sql, const PgParams& row, const MappedFile* sent_from = nullptr);
  static constexpr std::size_t kCopyPieceBytes = 1 << 20;
  // SQL without parameters, possibly several statements (DDL, BEGIN/COMMIT, SET). Never with
  // user input.
  Status Run(const char* sql);
  // The SQLSTATE of the last failed Exec/Run ("" if it succeeded or had none).
  const std::string& last_sqlstate() const { return last_sqlstate_; }
  // True when the connection to the server is lost; Reset() reconnects.
  bool Broken() const { return conn_ == nullptr || PQstatus(conn_) != CONNECTION_OK; }
  Status Reset();
  // Whether a statement sent or a result received at least kLargeIoBytes. libpq grows its
  // send and receive buffers to the largest message and frees them only with the connection,
  // so after a 480 MB upload an idle connection would keep ~500 MB: its owner replaces such a
  // connection with a fresh one when it is returned (postgres_repository.cc).
  static constexpr std::size_t kLargeIoBytes = 32 << 20;
  bool holds_large_buffers() const { return large_io_; }
  int backend_pid() const { return conn_ ? PQbackendPID(conn_) : 0; }  // for tests

 private:
  friend class PgTransaction;
  explicit PgConnection(PGconn* conn) : conn_(conn) {}
  // ROLLBACK that keeps last_sqlstate() (the error that caused it).
  void RollbackKeepingState();
  PGconn* conn_ = nullptr;
  std::string last_sqlstate_;
  bool large_io_ = false;
};

class PgTransaction {
 public:
  // begin_sql e.g. "BEGIN", "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY".
  static Result<PgTransaction> Begin(PgConnection& conn, const char* begin_sql = "BEGIN");
  PgTransaction(PgTransaction&& other) noexcept : conn_(other.conn_) { other.conn_ = nullptr; }
  PgTransaction& operator=(PgTransaction&&) = delete;
  PgTransaction(const PgTransaction&) = delete;
  PgTransaction& operator=(const PgTransaction&) = delete;
  ~PgTransaction();  // ROLLBACK unless committed

  Status Commit();

 private:
  explicit PgTransaction(PgConnection* conn) : conn_(conn) {}
  PgConnection* conn_ = nullptr;  // null once committed or rolled back
};

// True for SQLSTATEs after which re-running the whole transaction may succeed.
bool PgRetryable(std::string_view sqlstate);

}  // namespace motiondb
