// An acknowledged PutClip survives a SIGKILL of the process: SQLite (WAL + synchronous=NORMAL)
// and PostgreSQL (a committed transaction is the server's).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "storage/content_id.h"
#include "storage/sqlite/sqlite_repository.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

NewClip Numbered(int i) {
  NewClip c;
  c.name = "kill_" + std::to_string(i);
  c.clip = testing::MakeClip(4, 50, i);
  c.source = testing::SourceOf(c.clip);
  c.signature = testing::MakeSignature(c.clip, {0}, 1.0 + i, 0.5, i);
  return c;
}

class DurabilityTest : public ::testing::TestWithParam<testing::Backend> {};

TEST_P(DurabilityTest, AcknowledgedPutsSurviveSigkill) {
  testing::TestLibrary library(GetParam());
  MOTIONDB_REQUIRE_BACKEND(library);
  int pipe_fd[2];
  ASSERT_EQ(pipe(pipe_fd), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Child: write clips forever, acknowledging each committed one with its index.
    close(pipe_fd[0]);
    Result<std::unique_ptr<Repository>> repo = library.Open();
    if (!repo.ok()) _exit(2);
    for (int i = 0;; ++i) {
      if (!(*repo)->PutClip(Numbered(i)).ok()) _exit(3);
      if (write(pipe_fd[1], &i, sizeof i) != sizeof i) _exit(4);
    }
  }
  close(pipe_fd[1]);
  int last = -1;
  while (last < 20) {
    int i = 0;
    ASSERT_EQ(read(pipe_fd[0], &i, sizeof i), static_cast<ssize_t>(sizeof i));
    last = i;
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
  // Drain acknowledgements that were in flight before the kill.
  for (int i = 0; read(pipe_fd[0], &i, sizeof i) == static_cast<ssize_t>(sizeof i);) last = i;
  close(pipe_fd[0]);

  Result<std::unique_ptr<Repository>> repo = library.Open();
  ASSERT_TRUE(repo.ok()) << repo.status().ToString();
  for (int i = 0; i <= last; ++i) {
    const NewClip c = Numbered(i);
    Result<Clip> data = (*repo)->GetClipData(ContentId(c.source));
    ASSERT_TRUE(data.ok()) << "acknowledged clip " << i << ": " << data.status().ToString();
    EXPECT_EQ(data->motion.values, c.clip.motion.values);
  }
  Result<RepositoryStats> stats = (*repo)->GetStats();
  ASSERT_TRUE(stats.ok());
  // At most one more (committed but not yet acknowledged) than acknowledged.
  EXPECT_GE(stats->clips, last + 1);
  EXPECT_LE(stats->clips, last + 2);
}

INSTANTIATE_TEST_SUITE_P(Backends, DurabilityTest,
                         ::testing::Values(testing::Backend::kSqlite, testing::Backend::kPostgres),
                         testing::BackendParamName);

}  // namespace
}  // namespace motiondb
