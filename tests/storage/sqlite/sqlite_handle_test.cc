#include "storage/sqlite/sqlite_handle.h"

#include <gtest/gtest.h>

#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

constexpr int kRw = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;

std::int64_t Count(Database& db) {
  Result<Statement> st = db.Prepare("SELECT count(*) FROM t");
  EXPECT_TRUE(st.ok());
  EXPECT_TRUE(*st->Step());
  return st->Int(0);
}

TEST(SqliteHandleTest, TransactionRollsBackUnlessCommitted) {
  testing::TempDir dir;
  Result<Database> db = Database::Open(dir.File("t.sqlite"), kRw, 0);
  ASSERT_TRUE(db.ok());
  ASSERT_TRUE(db->Exec("CREATE TABLE t(x INTEGER PRIMARY KEY, y TEXT)").ok());
  {
    Result<Transaction> tx = Transaction::Begin(*db, Transaction::Mode::kImmediate);
    ASSERT_TRUE(tx.ok());
    Result<Statement> st = db->Prepare("INSERT INTO t(x, y) VALUES(?1, ?2)");
    ASSERT_TRUE(st.ok());
    ASSERT_TRUE(st->BindInt(1, 1).BindText(2, "a").Run().ok());
  }  // no Commit: rolled back
  EXPECT_EQ(Count(*db), 0);
  {
    Result<Transaction> tx = Transaction::Begin(*db, Transaction::Mode::kImmediate);
    ASSERT_TRUE(tx.ok());
    Result<Statement> st = db->Prepare("INSERT INTO t(x, y) VALUES(?1, ?2)");
    ASSERT_TRUE(st->BindInt(1, 1).BindText(2, "a").Run().ok());
    ASSERT_TRUE(tx->Commit().ok());
    EXPECT_FALSE(tx->Commit().ok()) << "a second commit must be refused";
  }
  EXPECT_EQ(Count(*db), 1);
}

TEST(SqliteHandleTest, ErrorCodesMapOnce) {
  testing::TempDir dir;
  const std::string path = dir.File("e.sqlite");
  Result<Database> a = Database::Open(path, kRw, 0);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(a->Exec("PRAGMA journal_mode = WAL").ok());
  ASSERT_TRUE(
      a->Exec("CREATE TABLE t(x INTEGER PRIMARY KEY, y TEXT NOT NULL CHECK(length(y) < 3))").ok());
  ASSERT_TRUE(a->Exec("INSERT INTO t VALUES(1, 'a')").ok());
  EXPECT_EQ(a->Exec("INSERT INTO t VALUES(1, 'b')").code(), StatusCode::kAlreadyExists);
  EXPECT_EQ(a->Exec("INSERT INTO t VALUES(2, NULL)").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(a->Exec("INSERT INTO t VALUES(3, 'long')").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(a->Prepare("SELEC nonsense").status().code(), StatusCode::kInternal);

  // A second writer while the first holds the write lock, with no busy wait: kUnavailable.
  Result<Database> b = Database::Open(path, kRw, 0);
  ASSERT_TRUE(b.ok());
  Result<Transaction> hold = Transaction::Begin(*a, Transaction::Mode::kImmediate);
  ASSERT_TRUE(hold.ok());
  Result<Transaction> second = Transaction::Begin(*b, Transaction::Mode::kImmediate);
  EXPECT_EQ(second.status().code(), StatusCode::kUnavailable) << second.status().ToString();
  EXPECT_NE(second.status().message().find("busy"), std::string::npos);

  // A read-only connection refuses writes as kUnavailable.
  Result<Database> ro = Database::Open(path, SQLITE_OPEN_READONLY, 0);
  ASSERT_TRUE(ro.ok());
  EXPECT_EQ(ro->Exec("INSERT INTO t VALUES(9, 'z')").code(), StatusCode::kUnavailable);
}

TEST(SqliteHandleTest, BlobReadsRanges) {
  testing::TempDir dir;
  Result<Database> db = Database::Open(dir.File("b.sqlite"), kRw, 0);
  ASSERT_TRUE(db.ok());
  ASSERT_TRUE(db->Exec("CREATE TABLE s(b BLOB)").ok());
  const std::string bytes = std::string("\0\1\2hello", 8);
  Result<Statement> st = db->Prepare("INSERT INTO s(b) VALUES(?1)");
  ASSERT_TRUE(st->BindBlob(1, bytes).Run().ok());
  Result<Statement> rowid = db->Prepare("SELECT rowid FROM s");
  ASSERT_TRUE(rowid.ok() && rowid->Step().ok());
  Result<Blob> blob = Blob::Open(*db, "s", "b", rowid->Int(0));
  ASSERT_TRUE(blob.ok()) << blob.status().ToString();
  EXPECT_EQ(blob->size(), 8);
  std::string part(5, '?');
  ASSERT_TRUE(blob->Read(3, part).ok());
  EXPECT_EQ(part, "hello");
  std::string past(4, '?');
  EXPECT_FALSE(blob->Read(6, past).ok());
  EXPECT_EQ(Blob::Open(*db, "s", "b", 999).status().code(), StatusCode::kInternal);
}

// Prepared statements on the connection, and how many of them are mid-step.
std::pair<int, int> StatementsOn(Database& db) {
  int all = 0, busy = 0;
  for (sqlite3_stmt* s = sqlite3_next_stmt(db.get(), nullptr); s != nullptr;
       s = sqlite3_next_stmt(db.get(), s)) {
    ++all;
    busy += sqlite3_stmt_busy(s) != 0;
  }
  return {all, busy};
}

TEST(SqliteHandleTest, CachedStatementsArePreparedOnceAndResetAfterUse) {
  testing::TempDir dir;
  Result<Database> db = Database::Open(dir.File("c.sqlite"), kRw, 0);
  ASSERT_TRUE(db.ok());
  ASSERT_TRUE(db->Exec("CREATE TABLE t(x INTEGER PRIMARY KEY, y TEXT)").ok());
  ASSERT_TRUE(db->Exec("INSERT INTO t VALUES(1, 'a'), (2, 'b'), (3, 'c')").ok());
  for (int i = 0; i < 3; ++i) {
    Result<CachedStatement> st = db->Cached("SELECT y FROM t WHERE x >= ?1 ORDER BY x");
    ASSERT_TRUE(st.ok()) << st.status().ToString();
    (*st)->BindInt(1, i + 1);
    Result<bool> row = (*st)->Step();
    ASSERT_TRUE(row.ok() && *row);
    EXPECT_EQ((*st)->Text(0), std::string(1, static_cast<char>('a' + i)));
    EXPECT_EQ(StatementsOn(*db), std::make_pair(1, 1));  // one statement, mid-step
  }
  // Every lease ended mid-result: the statement was reset (no open read), not re-prepared.
  EXPECT_EQ(StatementsOn(*db), std::make_pair(1, 0));
  {
    // Bindings were cleared too: an unbound ?1 is NULL, which matches no row.
    Result<CachedStatement> st = db->Cached("SELECT y FROM t WHERE x >= ?1 ORDER BY x");
    ASSERT_TRUE(st.ok());
    Result<bool> row = (*st)->Step();
    ASSERT_TRUE(row.ok());
    EXPECT_FALSE(*row);
  }
  ASSERT_TRUE(db->ExecCached("SAVEPOINT s").ok());
  ASSERT_TRUE(db->ExecCached("RELEASE s").ok());
  EXPECT_EQ(StatementsOn(*db), std::make_pair(3, 0));
  EXPECT_EQ(db->Cached("SELEC nonsense").status().code(), StatusCode::kInternal);
  EXPECT_EQ(db->ExecCached("INSERT INTO t VALUES(1, 'dup')").code(), StatusCode::kAlreadyExists);
  EXPECT_EQ(StatementsOn(*db).second, 0);
}

TEST(SqliteHandleTest, NestedUseOfOneCachedTextGetsItsOwnStatement) {
  testing::TempDir dir;
  Result<Database> db = Database::Open(dir.File("n.sqlite"), kRw, 0);
  ASSERT_TRUE(db.ok());
  ASSERT_TRUE(db->Exec("CREATE TABLE t(x INTEGER PRIMARY KEY)").ok());
  ASSERT_TRUE(db->Exec("INSERT INTO t VALUES(1), (2)").ok());
  const char* sql = "SELECT x FROM t WHERE x = ?1";
  Result<CachedStatement> outer = db->Cached(sql);
  ASSERT_TRUE(outer.ok());
  (*outer)->BindInt(1, 1);
  {
    Result<CachedStatement> inner = db->Cached(sql);
    ASSERT_TRUE(inner.ok());
    (*inner)->BindInt(1, 2);
    ASSERT_TRUE(*(*inner)->Step());
    EXPECT_EQ((*inner)->Int(0), 2);
    EXPECT_EQ(StatementsOn(*db).first, 2);
  }
  EXPECT_EQ(StatementsOn(*db).first, 1);  // the separate one is finalized with its lease
  ASSERT_TRUE(*(*outer)->Step());
  EXPECT_EQ((*outer)->Int(0), 1);  // the outer binding was not disturbed
  Result<CachedStatement> moved = std::move(outer).value();
  EXPECT_EQ((*moved)->Int(0), 1);
}

}  // namespace
}  // namespace motiondb
