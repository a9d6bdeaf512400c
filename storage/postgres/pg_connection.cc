#include "storage/postgres/pg_connection.h"

#include <algorithm>
#include <cstring>
#include <utility>

namespace motiondb {

namespace {

// Type OIDs from pg_type.h (stable across PostgreSQL versions).
constexpr unsigned kBoolOid = 16;
constexpr unsigned kByteaOid = 17;
constexpr unsigned kInt8Oid = 20;
constexpr unsigned kInt2Oid = 21;
constexpr unsigned kInt4Oid = 23;
constexpr unsigned kTextOid = 25;
constexpr unsigned kFloat8Oid = 701;
constexpr unsigned kTextArrayOid = 1009;

std::uint64_t ReadBigEndian(const char* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

std::string BigEndian(std::uint64_t v, int n) {
  std::string out(static_cast<std::size_t>(n), '\0');
  for (int i = n - 1; i >= 0; --i) {
    out[static_cast<std::size_t>(i)] = static_cast<char>(v & 0xff);
    v >>= 8;
  }
  return out;
}

void IgnoreNotice(void*, const char*) {}

std::string Trimmed(const char* s) {
  std::string m = s ? s : "";
  while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
  return m;
}

}  // namespace

bool PgRetryable(std::string_view sqlstate) { return sqlstate == "40001" || sqlstate == "40P01"; }

Status PgStatus(const PGresult* res, PGconn* conn, std::string_view what) {
  const char* state = res ? PQresultErrorField(res, PG_DIAG_SQLSTATE) : nullptr;
  const std::string sqlstate = state ? state : "";
  std::string message;
  if (res) {
    const char* primary = PQresultErrorField(res, PG_DIAG_MESSAGE_PRIMARY);
    message = primary ? primary : Trimmed(PQresultErrorMessage(res));
    if (const char* detail = PQresultErrorField(res, PG_DIAG_MESSAGE_DETAIL)) {
      message += std::string(" (") + detail + ")";
    }
  }
  if (message.empty() && conn) message = Trimmed(PQerrorMessage(conn));
  if (message.empty()) message = "unknown PostgreSQL error";
  std::string text = std::string(what) + ": " + message;
  if (!sqlstate.empty()) text += " [SQLSTATE " + sqlstate + "]";

  const std::string_view cls =
      std::string_view(sqlstate).substr(0, std::min<std::size_t>(2, sqlstate.size()));
  if (sqlstate.empty() || (conn && PQstatus(conn) != CONNECTION_OK)) {
    return Unavailable(text);  // no SQLSTATE: the connection failed
  }
  if (sqlstate == "23505") return AlreadyExists(text);
  if (cls == "23" || cls == "22") return InvalidArgument(text);
  if (PgRetryable(sqlstate) || cls == "08" || cls == "53" || cls == "57" || sqlstate == "25006") {
    return Unavailable(text);
  }
  return Internal(text);
}

PgResult& PgResult::operator=(PgResult&& other) noexcept {
  if (this != &other) {
    if (res_) PQclear(res_);
    res_ = other.res_;
    other.res_ = nullptr;
  }
  return *this;
}

PgResult::~PgResult() {
  if (res_) PQclear(res_);
}

std::int64_t PgResult::Int(int row, int col) const {
  if (IsNull(row, col)) return 0;
  const char* p = PQgetvalue(res_, row, col);
  switch (PQftype(res_, col)) {
    case kInt8Oid:
      return static_cast<std::int64_t>(ReadBigEndian(p, 8));
    case kInt4Oid:
      return static_cast<std::int32_t>(ReadBigEndian(p, 4));
    case kInt2Oid:
      return static_cast<std::int16_t>(ReadBigEndian(p, 2));
    case kBoolOid:
      return p[0] != 0;
    default:
      return 0;  // a bug in the calling SQL; its tests would see 0
  }
}

double PgResult::Double(int row, int col) const {
  if (IsNull(row, col) || PQftype(res_, col) != kFloat8Oid) return 0.0;
  const std::uint64_t bits = ReadBigEndian(PQgetvalue(res_, row, col), 8);
  double d;
  std::memcpy(&d, &bits, sizeof d);
  return d;
}

std::int64_t PgResult::Affected() const {
  const char* n = res_ ? PQcmdTuples(res_) : nullptr;
  return n && *n ? std::stoll(n) : 0;
}

PgParams& PgParams::View(unsigned oid, std::string_view v) {
  Param p;
  p.oid = oid;
  p.view = v.data();
  p.length = static_cast<int>(v.size());
  params_.push_back(std::move(p));
  return *this;
}

PgParams& PgParams::Fixed(unsigned oid, std::uint64_t bits, int n) {
  Param p;
  p.oid = oid;
  p.owned = BigEndian(bits, n);
  params_.push_back(std::move(p));
  return *this;
}

PgParams& PgParams::Text(std::string_view v) { return View(kTextOid, v); }
PgParams& PgParams::Bytea(std::string_view v) { return View(kByteaOid, v); }
PgParams& PgParams::Int2(std::int16_t v) {
  return Fixed(kInt2Oid, static_cast<std::uint16_t>(v), 2);
}
PgParams& PgParams::Int4(std::int32_t v) {
  return Fixed(kInt4Oid, static_cast<std::uint32_t>(v), 4);
}
PgParams& PgParams::Int8(std::int64_t v) {
  return Fixed(kInt8Oid, static_cast<std::uint64_t>(v), 8);
}
PgParams& PgParams::Float8(double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  return Fixed(kFloat8Oid, bits, 8);
}

PgParams& PgParams::Null() {
  Param p;
  p.null = true;
  params_.push_back(std::move(p));
  return *this;
}

PgParams& PgParams::TextArray(const std::vector<std::string>& values) {
  Param p;
  p.oid = kTextArrayOid;
  p.format = 0;
  p.owned = "{";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) p.owned += ',';
    p.owned += '"';
    for (char c : values[i]) {
      if (c == '"' || c == '\\') p.owned += '\\';
      p.owned += c;
    }
    p.owned += '"';
  }
  p.owned += '}';
  params_.push_back(std::move(p));
  return *this;
}

Result<PgConnection> PgConnection::Connect(const std::string& conninfo) {
  // expand_dbname: the URI's own settings override the defaults given before it.
  const char* keys[] = {"connect_timeout", "dbname", "fallback_application_name", nullptr};
  const char* values[] = {"10", conninfo.c_str(), "motiondb", nullptr};
  PGconn* conn = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (!conn) return Unavailable("PostgreSQL: out of memory for a connection");
  PgConnection c(conn);
  if (PQstatus(conn) != CONNECTION_OK) {
    return Unavailable("cannot connect to PostgreSQL: " + Trimmed(PQerrorMessage(conn)));
  }
  PQsetNoticeProcessor(conn, IgnoreNotice, nullptr);
  return c;
}

PgConnection& PgConnection::operator=(PgConnection&& other) noexcept {
  if (this != &other) {
    if (conn_) PQfinish(conn_);
    conn_ = std::exchange(other.conn_, nullptr);
    last_sqlstate_ = std::move(other.last_sqlstate_);
    large_io_ = std::exchange(other.large_io_, false);
  }
  return *this;
}

PgConnection::~PgConnection() {
  if (conn_) PQfinish(conn_);
}

Result<PgResult> PgConnection::Exec(std::string_view sql, const PgParams& params) {
  last_sqlstate_.clear();
  const std::size_t n = params.params_.size();
  std::vector<unsigned> types(n);
  std::vector<const char*> values(n);
  std::vector<int> lengths(n), formats(n);
  std::size_t sent = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const PgParams::Param& p = params.params_[i];
    types[i] = p.oid;
    formats[i] = p.format;
    if (p.null) {
      values[i] = nullptr;
    } else {
      values[i] = p.bytes().data();
      lengths[i] = static_cast<int>(p.bytes().size());
    }
    sent += static_cast<std::size_t>(lengths[i]);
  }
  if (sent >= kLargeIoBytes) large_io_ = true;
  const std::string text(sql);
  PGresult* raw = PQexecParams(conn_, text.c_str(), static_cast<int>(n), types.data(),
                               values.data(), lengths.data(), formats.data(),
                               /*resultFormat=*/1);
  const ExecStatusType st = raw ? PQresultStatus(raw) : PGRES_FATAL_ERROR;
  if (st == PGRES_TUPLES_OK && !large_io_) {
    std::size_t received = 0;
    const int rows = PQntuples(raw), cols = PQnfields(raw);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) received += static_cast<std::size_t>(PQgetlength(raw, r, c));
    }
    if (received >= kLargeIoBytes) large_io_ = true;
  }
  if (st == PGRES_COMMAND_OK || st == PGRES_TUPLES_OK) return PgResult(raw);
  const char* state = raw ? PQresultErrorField(raw, PG_DIAG_SQLSTATE) : nullptr;
  last_sqlstate_ = state ? state : "";
  Status s = PgStatus(raw, conn_, "PostgreSQL statement failed");
  if (raw) PQclear(raw);
  return s;
}

Status PgConnection::CopyRow(const char* copy_sql, const PgParams& row,
                             const MappedFile* sent_from) {
  last_sqlstate_.clear();
  for (const PgParams::Param& p : row.params_) {
    if (p.format != 1) return Internal("CopyRow takes binary-format values only");
  }
  {
    PgResult start(PQexec(conn_, copy_sql));
    if (PQresultStatus(start.get()) != PGRES_COPY_IN) {
      const char* state = PQresultErrorField(start.get(), PG_DIAG_SQLSTATE);
      last_sqlstate_ = state ? state : "";
      return PgStatus(start.get(), conn_, "PostgreSQL COPY failed to start");
    }
  }
  const auto put = [this, sent_from](const char* data, std::size_t n) {
    for (std::size_t at = 0; at < n; at += kCopyPieceBytes) {
      const std::size_t piece = std::min(kCopyPieceBytes, n - at);
      if (PQputCopyData(conn_, data + at, static_cast<int>(piece)) != 1) return false;
      // libpq has copied the piece: a mapped source's pages can go (MappedFile::Release).
      if (sent_from != nullptr) sent_from->Release(data + at, data + at + piece);
    }
    return true;
  };
  // The binary COPY file format: signature, flags, header extension length; per row the field
  // count, then each field as its length (-1 for NULL) and bytes; a field count of -1 ends it.
  std::string head("PGCOPY\n\377\r\n\0", 11);
  head += BigEndian(0, 4) + BigEndian(0, 4);
  head += BigEndian(static_cast<std::uint32_t>(row.params_.size()), 2);
  bool ok = put(head.data(), head.size());
  std::size_t sent = head.size();
  for (const PgParams::Param& p : row.params_) {
    if (!ok) break;
    const std::string_view value = p.bytes();
    const std::string length =
        p.null ? BigEndian(0xffffffffu, 4) : BigEndian(static_cast<std::uint32_t>(value.size()), 4);
    ok = put(length.data(), length.size()) && (p.null || put(value.data(), value.size()));
    sent += value.size();
  }
  const std::string trailer = BigEndian(0xffffu, 2);
  ok = ok && put(trailer.data(), trailer.size());
  if (sent >= kLargeIoBytes) large_io_ = true;
  // On a failed send the COPY is ended with an error, so the server rolls it back.
  if (PQputCopyEnd(conn_, ok ? nullptr : "the client failed to send the row") != 1) ok = false;
  Status status = Status::Ok();
  // The COPY's result, then the end of the command (PQgetResult returns null).
  while (PGresult* raw = PQgetResult(conn_)) {
    PgResult r(raw);
    if (PQresultStatus(raw) != PGRES_COMMAND_OK && status.ok()) {
      const char* state = PQresultErrorField(raw, PG_DIAG_SQLSTATE);
      last_sqlstate_ = state ? state : "";
      status = PgStatus(raw, conn_, "PostgreSQL COPY failed");
    }
  }
  if (status.ok() && !ok) return PgStatus(nullptr, conn_, "PostgreSQL COPY failed");
  return status;
}

Status PgConnection::Run(const char* sql) {
  last_sqlstate_.clear();
  PGresult* res = PQexec(conn_, sql);
  const ExecStatusType st = res ? PQresultStatus(res) : PGRES_FATAL_ERROR;
  if (st == PGRES_COMMAND_OK || st == PGRES_TUPLES_OK) {
    PQclear(res);
    return Status::Ok();
  }
  const char* state = res ? PQresultErrorField(res, PG_DIAG_SQLSTATE) : nullptr;
  last_sqlstate_ = state ? state : "";
  Status s = PgStatus(res, conn_, std::string("running ") + std::string(sql).substr(0, 60));
  if (res) PQclear(res);
  return s;
}

Status PgConnection::Reset() {
  if (!conn_) return Unavailable("PostgreSQL connection was never opened");
  PQreset(conn_);
  if (PQstatus(conn_) != CONNECTION_OK) {
    return Unavailable("cannot reconnect to PostgreSQL: " + Trimmed(PQerrorMessage(conn_)));
  }
  PQsetNoticeProcessor(conn_, IgnoreNotice, nullptr);
  return Status::Ok();
}

Result<PgTransaction> PgTransaction::Begin(PgConnection& conn, const char* begin_sql) {
  MOTIONDB_RETURN_IF_ERROR(conn.Run(begin_sql));
  return PgTransaction(&conn);
}

void PgConnection::RollbackKeepingState() {
  if (PGresult* res = PQexec(conn_, "ROLLBACK")) PQclear(res);
}

PgTransaction::~PgTransaction() {
  if (conn_) conn_->RollbackKeepingState();
}

Status PgTransaction::Commit() {
  if (!conn_) return Internal("transaction already finished");
  PgConnection* conn = conn_;
  conn_ = nullptr;
  return conn->Run("COMMIT");
}

}  // namespace motiondb
