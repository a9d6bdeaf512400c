// motiondb-admin: library maintenance that works on the database directly, not through
// motiondbd. Moves a library between backends without loss (storage/library_copy.h):
//
//   motiondb-admin copy   --from DB --to DB      any two of: SQLite file, postgresql:// URI
//   motiondb-admin export --db DB --out FILE     DB -> a new SQLite file (a portable backup,
//                                                  every source inside it)
//   motiondb-admin import --in FILE --db DB      a SQLite file -> DB
//
// Every copied clip is read back and compared with the source unless --no-verify. Re-running
// after an interruption copies only the clips still missing. Exit 0 on success, 1 on a
// storage error or a difference, 2 on bad arguments.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <string>

#include "storage/library_copy.h"
#include "storage/open_repository.h"
#include "storage/postgres/postgres_repository.h"

namespace {

// `one_file`: a SQLite destination keeps every source in its rows (an export is one file).
int Copy(const std::string& from, const std::string& to, bool verify, bool quiet,
         bool one_file = false) {
  using motiondb::DisplayDatabase;
  if (from == to) {
    std::fprintf(stderr, "motiondb-admin: source and destination are the same database\n");
    return 2;
  }
  if (!motiondb::IsPostgresUri(from) && !std::filesystem::exists(from)) {
    std::fprintf(stderr, "motiondb-admin: source %s does not exist\n", from.c_str());
    return 2;
  }
  auto src = motiondb::OpenRepository(from);
  if (!src.ok()) {
    std::fprintf(stderr, "motiondb-admin: %s\n", src.status().ToString().c_str());
    return 1;
  }
  motiondb::OpenOptions to_options;
  to_options.sqlite_source_files = !one_file;
  auto dst = motiondb::OpenRepository(to, to_options);
  if (!dst.ok()) {
    std::fprintf(stderr, "motiondb-admin: %s\n", dst.status().ToString().c_str());
    return 1;
  }
  motiondb::CopyOptions options;
  options.verify = verify;
  std::int64_t n = 0;
  options.on_clip = [&](const motiondb::ClipInfo&, bool) {
    ++n;
    if (!quiet && n % 100 == 0)
      std::fprintf(stderr, "  %lld clips...\n", static_cast<long long>(n));
  };
  auto report = motiondb::CopyLibrary(**src, **dst, options);
  if (!report.ok()) {
    std::fprintf(stderr, "motiondb-admin: %s\n", report.status().ToString().c_str());
    return 1;
  }
  const std::string verified =
      verify ? "verified " + std::to_string(report->verified) + " equal" : "not verified";
  std::printf(
      "copied %lld clips (%lld new, %lld already there), %lld signatures, %lld source bytes "
      "from %s to %s; %s\n",
      static_cast<long long>(report->clips), static_cast<long long>(report->created),
      static_cast<long long>(report->clips - report->created),
      static_cast<long long>(report->signatures), static_cast<long long>(report->source_bytes),
      DisplayDatabase(from).c_str(), DisplayDatabase(to).c_str(), verified.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"motiondb-admin: copy a motiondb library between SQLite and PostgreSQL"};
  app.require_subcommand(1);
  bool no_verify = false, quiet = false;
  app.add_flag("--no-verify", no_verify, "Do not read every clip back and compare");
  app.add_flag("--quiet", quiet, "No progress lines");
  app.fallthrough();

  std::string from, to, db, file;
  CLI::App* copy = app.add_subcommand("copy", "Copy every clip from one library to another");
  copy->add_option("--from", from, "Source: SQLite file or postgresql:// URI")->required();
  copy->add_option("--to", to, "Destination (created/migrated as needed)")->required();
  CLI::App* exp = app.add_subcommand("export", "Copy a library into a new SQLite file");
  exp->add_option("--db", db, "Library to export: SQLite file or postgresql:// URI")->required();
  exp->add_option("--out", file, "New SQLite file (must not exist)")->required();
  CLI::App* imp = app.add_subcommand("import", "Copy a SQLite file's clips into a library");
  imp->add_option("--in", file, "SQLite file made by export (or any motiondb SQLite file)")
      ->required();
  imp->add_option("--db", db, "Destination: SQLite file or postgresql:// URI")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (*copy) return Copy(from, to, !no_verify, quiet);
  if (*exp) {
    if (std::filesystem::exists(file)) {
      std::fprintf(stderr, "motiondb-admin: %s exists; export writes a new file\n", file.c_str());
      return 2;
    }
    return Copy(db, file, !no_verify, quiet, /*one_file=*/true);
  }
  if (!std::filesystem::exists(file)) {
    std::fprintf(stderr, "motiondb-admin: %s does not exist\n", file.c_str());
    return 2;
  }
  return Copy(file, db, !no_verify, quiet);
}
