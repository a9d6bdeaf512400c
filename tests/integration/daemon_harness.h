// Test harness for the integration tests: a real motiondbd child process on a free loopback
// port (it listens on port 0 and the harness reads the chosen port from its log) with a fresh
// library, and the real motiondb CLI run through popen.
//
// Backends: the library is a SQLite file (the path the test names) unless
// MOTIONDB_TEST_POSTGRES is set (scripts/with-postgres.sh sets it to a throw-away server's
// URI). Then every daemon gets `--db <that URI>?options=-csearch_path=<schema>`, a schema of
// its own named after the test's path (the same path, the same schema: a restarted daemon
// finds its library), so the same tests run on both backends. A test that is about SQLite by
// nature (a file on a full tmpfs, a read-only file) asks for DaemonDb::kSqliteFile and says
// why. The schemas are left to the throw-away server, which with-postgres.sh deletes.
#pragma once

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/test_support.h"

namespace motiondb::testing {

namespace fs = std::filesystem;

// A fresh temporary folder, removed on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path_ = fs::temp_directory_path() /
            ("motiondb_it_" + tag + "_" + std::to_string(::getpid()) + "_" +
             std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

inline std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

// The PostgreSQL server of this run ("" = the integration suite runs on SQLite).
inline std::string TestPostgresUri() {
  const char* uri = std::getenv("MOTIONDB_TEST_POSTGRES");
  return uri ? uri : "";
}

inline bool IsPostgresDb(const std::string& db) {
  return db.rfind("postgresql://", 0) == 0 || db.rfind("postgres://", 0) == 0;
}

// Runs SQL (never with input from outside the test) with psql on a PostgreSQL --db value;
// returns psql's exit code. Output is discarded.
inline int Psql(const std::string& db, const std::string& sql) {
  const std::string cmd =
      "psql -X -q -v ON_ERROR_STOP=1 " + ShellQuote(db) + " -c " + ShellQuote(sql) + " >/dev/null";
  return std::system(cmd.c_str());
}

// Runs SQL (constant text of the test) with psql on a PostgreSQL --db value; returns its
// stdout like the sqlite3 shell's (one row per line, columns separated by '|'), or
// "<psql failed: ...>".
inline std::string PsqlQuery(const std::string& db, const std::string& sql,
                             const fs::path& scratch) {
  const fs::path sql_file = scratch / "query.psql";
  if (FILE* f = std::fopen(sql_file.c_str(), "w")) {
    std::fputs(sql.c_str(), f);
    std::fclose(f);
  }
  const std::string cmd = "psql -X -q -A -t -F '|' -v ON_ERROR_STOP=1 " + ShellQuote(db) + " -f " +
                          ShellQuote(sql_file.string()) + " 2>&1";
  std::string text;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return "<psql failed: popen>";
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
  const int status = ::pclose(p);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return "<psql failed: " + text + ">";
  return text;
}

// The base URI with the libpq option that makes `schema` the search_path.
inline std::string PostgresSchemaUri(const std::string& base, const std::string& schema) {
  return base + (base.find('?') == std::string::npos ? "?" : "&") + "options=-csearch_path%3D" +
         schema;
}

// The --db value for a test's library at `sqlite_path` on this run's backend (see the top of
// this file). On PostgreSQL the schema is created here (idempotent); "" if that failed.
inline std::string TestDatabase(const fs::path& sqlite_path) {
  const std::string base = TestPostgresUri();
  if (base.empty()) return sqlite_path.string();
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016zx", std::hash<std::string>{}(sqlite_path.string()));
  const std::string schema = std::string("it_") + hex;
  if (Psql(base, "CREATE SCHEMA IF NOT EXISTS " + schema) != 0) return "";
  return PostgresSchemaUri(base, schema);
}

// Which library a Daemon gets.
enum class DaemonDb {
  kTestBackend,  // this run's backend: SQLite at the path, or a PostgreSQL schema for it
  kSqliteFile,   // always the SQLite file at the path (a test about files; say why)
};

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs `motiondb --server ADDRESS ARGS...` and captures stdout, stderr and the exit code.
inline CliResult RunCli(const std::string& address, const std::vector<std::string>& args,
                        const fs::path& scratch) {
  static int counter = 0;
  const fs::path err_file = scratch / ("cli_stderr_" + std::to_string(++counter) + ".txt");
  std::string cmd = ShellQuote((BinDir() / "motiondb").string());
  if (!address.empty()) cmd += " --server " + ShellQuote(address);
  for (const auto& a : args) cmd += " " + ShellQuote(a);
  cmd += " 2>" + ShellQuote(err_file.string()) + " </dev/null";
  CliResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = ReadFile(err_file);
  std::error_code ec;
  fs::remove(err_file, ec);
  return r;
}

// motiondbd as a child process. Start() returns once its health service answers SERVING.
class Daemon {
 public:
  // db: a SQLite path (mapped by `which`, see DaemonDb) or a PostgreSQL URI (used as is).
  Daemon(const fs::path& db, fs::path log, DaemonDb which = DaemonDb::kTestBackend)
      : log_(std::move(log)) {
    db_ = IsPostgresDb(db.string()) || which == DaemonDb::kSqliteFile ? db.string()
                                                                      : TestDatabase(db);
  }
  ~Daemon() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  // extra: more motiondbd flags. Fails the current test (and returns false) on timeout.
  bool Start(const std::vector<std::string>& extra = {}) {
    const std::string bin = (BinDir() / "motiondbd").string();
    if (db_.empty()) {
      ADD_FAILURE() << "no library: creating its PostgreSQL schema failed";
      return false;
    }
    std::vector<std::string> args = {bin, "--listen", listen_, "--db", db_};
    args.insert(args.end(), extra.begin(), extra.end());
    const std::size_t log_start = fs::exists(log_) ? fs::file_size(log_) : 0;
    pid_ = ::fork();
    if (pid_ == 0) {
      FILE* f = std::fopen(log_.c_str(), "a");
      if (f) ::dup2(::fileno(f), STDERR_FILENO);
      for (const auto& [name, value] : env_) ::setenv(name.c_str(), value.c_str(), 1);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(bin.c_str(), argv.data());
      ::_exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    const std::regex port_re("port=(\\d+)|\"port\":(\\d+)");
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        ADD_FAILURE() << "motiondbd exited during start; log:\n" << LogText();
        return false;
      }
      const std::string text = LogText().substr(log_start);
      std::smatch m;
      if (port_ == 0 && std::regex_search(text, m, port_re)) {
        port_ = std::stoi(m[1].matched ? m[1].str() : m[2].str());
      }
      if (port_ != 0 && Serving()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ADD_FAILURE() << "motiondbd did not become SERVING; log:\n" << LogText();
    return false;
  }

  bool Serving() const {
    auto channel = grpc::CreateChannel(address(), credentials_);
    auto stub = grpc::health::v1::Health::NewStub(channel);
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(500));
    grpc::health::v1::HealthCheckRequest req;
    grpc::health::v1::HealthCheckResponse resp;
    return stub->Check(&ctx, req, &resp).ok() &&
           resp.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  }

  // Sends sig and waits (up to 30 s) for the process; returns its exit code, or -1 if it was
  // killed by a signal or did not exit in time.
  int Stop(int sig = SIGTERM) {
    if (pid_ <= 0) return -1;
    ::kill(pid_, sig);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    int status = 0;
    while (std::chrono::steady_clock::now() < deadline) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        port_ = 0;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }

  // Before Start: the --listen value (default 127.0.0.1:0; the harness connects to
  // 127.0.0.1:PORT, so 0.0.0.0:0 works too) and the credentials Serving() connects with
  // (default plaintext; a TLS daemon needs grpc::SslCredentials).
  void set_listen(std::string listen) { listen_ = std::move(listen); }
  void set_channel_credentials(std::shared_ptr<grpc::ChannelCredentials> credentials) {
    credentials_ = std::move(credentials);
  }
  // Before Start: an environment variable for the daemon (e.g. MOTIONDB_ANN_MIN_CLIPS).
  void set_env(std::string name, std::string value) {
    env_.emplace_back(std::move(name), std::move(value));
  }

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string LogText() const { return ReadFile(log_); }
  // The child's pid while it runs, else -1.
  pid_t pid() const { return pid_; }
  // The --db value it is started with, and whether that is PostgreSQL.
  const std::string& db() const { return db_; }
  bool on_postgres() const { return IsPostgresDb(db_); }

 private:
  std::string db_;
  fs::path log_;
  pid_t pid_ = -1;
  int port_ = 0;
  std::string listen_ = "127.0.0.1:0";
  std::vector<std::pair<std::string, std::string>> env_;
  std::shared_ptr<grpc::ChannelCredentials> credentials_ = grpc::InsecureChannelCredentials();
};

// `motiondb --json ARGS...` against `d`: its output parsed, or null (with a test failure)
// when the command failed.
inline nlohmann::json RunJson(const Daemon& d, std::vector<std::string> args,
                              const fs::path& scratch) {
  args.insert(args.begin(), "--json");
  CliResult r = RunCli(d.address(), args, scratch);
  EXPECT_EQ(r.exit_code, 0) << args[1] << ": " << r.err;
  if (r.exit_code != 0) return nlohmann::json();
  return nlohmann::json::parse(r.out);
}

}  // namespace motiondb::testing
