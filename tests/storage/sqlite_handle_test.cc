#include "storage/sqlite_handle.h"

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
  Result<Blob> blob = Blob::Open(*db, "s", "b", db->LastInsertRowid());
  ASSERT_TRUE(blob.ok()) << blob.status().ToString();
  EXPECT_EQ(blob->size(), 8);
  std::string part(5, '?');
  ASSERT_TRUE(blob->Read(3, part).ok());
  EXPECT_EQ(part, "hello");
  std::string past(4, '?');
  EXPECT_FALSE(blob->Read(6, past).ok());
  EXPECT_EQ(Blob::Open(*db, "s", "b", 999).status().code(), StatusCode::kInternal);
}

}  // namespace
}  // namespace motiondb
