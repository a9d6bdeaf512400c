"""Runs README.md's worked example as a user would paste it, so the README and the program
cannot drift apart.

The shell blocks (```sh) of the section "## A worked example" (its subsections included) are
taken from README.md itself and run, in order, in one bash with `set -euo pipefail`, against a
real motiondbd on a loopback port. The folder they run in looks like a fresh clone: `build/bin`
is the built binaries and `../shared` is the shared folder beside the project (the corpus's
parent), so the README's relative paths mean what they mean to a user. The one change made to
the text: the README's default address 127.0.0.1:50051 becomes the test daemon's address.

Exit 0 when every command succeeded, 1 when one failed (its output and the daemon's log are
printed), 77 (ctest: skipped) when the corpus is absent, unless MOTIONDB_REQUIRE_TOOLS=1.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
from daemon import Daemon, environment  # noqa: E402

SECTION = "## A worked example"
DEFAULT_ADDRESS = "127.0.0.1:50051"


def worked_example(readme_text):
    """The ```sh blocks between SECTION and the next level-2 heading, in order."""
    start = readme_text.find("\n" + SECTION + "\n")
    if start < 0:
        raise SystemExit("FAIL: README.md has no section %r" % SECTION)
    rest = readme_text[start + len(SECTION) + 2:]
    end = re.search(r"^## ", rest, re.M)
    section = rest[:end.start()] if end else rest
    blocks = re.findall(r"^```sh\n(.*?)^```", section, re.M | re.S)
    if not blocks:
        raise SystemExit("FAIL: the section %r has no ```sh block" % SECTION)
    return blocks


def main():
    env = environment()
    source = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    corpus = os.path.realpath(env["corpus"])
    missing = 1 if os.environ.get("MOTIONDB_REQUIRE_TOOLS") == "1" else 77
    if not os.path.isdir(corpus):
        print("SKIPPED: corpus not found at %s; the worked example reads it" % corpus)
        return missing

    with open(os.path.join(source, "README.md"), encoding="utf-8") as f:
        blocks = worked_example(f.read())

    work = tempfile.mkdtemp(prefix="motiondb-readme-")
    try:
        project = os.path.join(work, "project")
        os.makedirs(os.path.join(project, "build"))
        os.symlink(os.path.realpath(env["bin_dir"]), os.path.join(project, "build", "bin"))
        os.symlink(os.path.dirname(corpus), os.path.join(work, "shared"))
        for name in ("scripts", "examples", "client", "deploy"):
            if os.path.exists(os.path.join(source, name)):
                os.symlink(os.path.join(source, name), os.path.join(project, name))

        daemon_dir = os.path.join(work, "daemon")
        os.makedirs(daemon_dir)
        daemon = Daemon(env["bin_dir"], daemon_dir)
        try:
            script = "set -euo pipefail\nset -x\n" + "\n".join(blocks)
            script = script.replace(DEFAULT_ADDRESS, daemon.address)
            child_env = dict(os.environ)
            child_env["MOTIONDB_SERVER"] = daemon.address
            child_env["PYTHONPATH"] = os.environ.get("PYTHONPATH", "")
            run = subprocess.run(["bash", "-c", script], cwd=project, env=child_env,
                                 stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, timeout=900)
            print(run.stdout.decode("utf-8", "replace"))
            if run.returncode != 0:
                print("FAIL: the worked example stopped with exit code %d (the last command "
                      "traced above failed)" % run.returncode)
                print("---- motiondbd log ----\n" + daemon.log_text()[-4000:])
                return 1
        finally:
            code = daemon.stop()
            if code != 0:
                print("FAIL: motiondbd exited with %s at SIGTERM" % code)
                return 1
        print("OK: %d shell block(s) of %r ran, every command succeeded" % (len(blocks), SECTION))
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
