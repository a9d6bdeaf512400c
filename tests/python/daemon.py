"""Starts a real motiondbd for the Python tests: loopback, port 0 (the daemon reports the port
it got in its JSON log), a fresh SQLite file in a temporary folder, SIGTERM at the end.
MOTIONDB_DAEMON_WRAPPER (e.g. "gdb -batch -ex run -ex bt --args") runs it under a debugger."""
import os
import re
import signal
import subprocess
import time


class Daemon:
    def __init__(self, bin_dir, workdir, extra_args=()):
        self.log_path = os.path.join(workdir, "daemon.log")
        self._log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(
            os.environ.get("MOTIONDB_DAEMON_WRAPPER", "").split()
            + [os.path.join(bin_dir, "motiondbd"), "--listen", "127.0.0.1:0",
             "--db", os.path.join(workdir, "db.sqlite"), "--log-format", "json"]
            + list(extra_args),
            stderr=self._log, stdout=self._log, stdin=subprocess.DEVNULL)
        deadline = time.time() + 30
        self.port = None
        while time.time() < deadline and self.port is None:
            m = re.search(r'"port":(\d+)', self.log_text())
            if m:
                self.port = int(m.group(1))
            elif self.proc.poll() is not None:
                raise RuntimeError("motiondbd exited with %s: %s"
                                   % (self.proc.returncode, self.log_text()))
            else:
                time.sleep(0.05)
        if self.port is None:
            self.proc.kill()
            raise RuntimeError("motiondbd did not report its port: " + self.log_text())
        self.address = "127.0.0.1:%d" % self.port

    def log_text(self):
        with open(self.log_path, "rb") as f:
            return f.read().decode("utf-8", "replace")

    def stop(self):
        """SIGTERM, then the exit code (0 for a clean shutdown)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout=30)
        finally:
            self._log.close()


def environment():
    """The test settings ctest passes (tests/CMakeLists.txt), with source-tree defaults."""
    here = os.path.dirname(os.path.abspath(__file__))
    src = os.path.dirname(os.path.dirname(here))
    return {
        "bin_dir": os.environ.get("MOTIONDB_BIN_DIR", os.path.join(src, "build", "bin")),
        "corpus": os.environ.get("MOTIONDB_CORPUS",
                                 os.path.join(os.path.dirname(src), "shared", "corpus")),
        "fixtures": os.environ.get("MOTIONDB_TEST_DATA", os.path.join(src, "tests", "data")),
    }
