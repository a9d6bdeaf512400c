// Test helpers for TLS: a throwaway PKI made with the `openssl` command (a CA, a server
// certificate for 127.0.0.1/localhost, a client certificate, and a second "rogue" CA with its
// own client certificate), and running a command line with its output captured.
// Used by tests/integration/security_test.cc and tests/server/tls_test.cc.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace motiondb::testing {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command line (stdin /dev/null unless the line redirects it).
inline CommandResult RunCommand(const std::string& command_line) {
  CommandResult r;
  FILE* p = ::popen(("(" + command_line + ") </dev/null 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline bool HaveOpenssl() { return RunCommand("openssl version").exit_code == 0; }

// PEM files in one folder. All keys are EC P-256, unencrypted; certificates last two days.
struct TestPki {
  std::filesystem::path ca_cert, server_cert, server_key, client_cert, client_key;
  std::filesystem::path rogue_ca_cert, rogue_client_cert, rogue_client_key;
  std::string error;  // non-empty when generation failed (with openssl's output)
  bool ok() const { return error.empty(); }
};

namespace pki_detail {

inline bool Run(const std::string& cmd, std::string* error) {
  CommandResult r = RunCommand(cmd);
  if (r.exit_code != 0) *error = "command failed: " + cmd + "\n" + r.output;
  return r.exit_code == 0;
}

inline std::string Q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// A self-signed CA certificate and key.
inline bool MakeCa(const std::filesystem::path& dir, const std::string& name, std::string* error) {
  return Run(
      "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 2"
      " -subj /CN=" +
          name + " -keyout " + Q(dir / (name + ".key")) + " -out " + Q(dir / (name + ".pem")) +
          " -addext basicConstraints=critical,CA:TRUE"
          " -addext keyUsage=critical,keyCertSign,cRLSign",
      error);
}

// A leaf key and certificate signed by the CA `ca`, with the given extensions file lines.
inline bool MakeLeaf(const std::filesystem::path& dir, const std::string& ca,
                     const std::string& name, const std::string& extensions, std::string* error) {
  const auto ext = dir / (name + ".ext");
  std::ofstream(ext) << extensions;
  return Run("openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -subj /CN=" +
                 name + " -keyout " + Q(dir / (name + ".key")) + " -out " +
                 Q(dir / (name + ".csr")),
             error) &&
         Run("openssl x509 -req -days 2 -in " + Q(dir / (name + ".csr")) + " -CA " +
                 Q(dir / (ca + ".pem")) + " -CAkey " + Q(dir / (ca + ".key")) +
                 " -CAcreateserial -CAserial " + Q(dir / (ca + ".srl")) + " -extfile " + Q(ext) +
                 " -out " + Q(dir / (name + ".pem")),
             error);
}

}  // namespace pki_detail

inline TestPki MakeTestPki(const std::filesystem::path& dir) {
  using namespace pki_detail;
  TestPki p;
  const std::string server_ext =
      "basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature\n"
      "extendedKeyUsage=serverAuth\nsubjectAltName=IP:127.0.0.1,DNS:localhost\n";
  const std::string client_ext =
      "basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature\n"
      "extendedKeyUsage=clientAuth\n";
  const bool ok =
      MakeCa(dir, "ca", &p.error) && MakeLeaf(dir, "ca", "server", server_ext, &p.error) &&
      MakeLeaf(dir, "ca", "client", client_ext, &p.error) && MakeCa(dir, "rogue-ca", &p.error) &&
      MakeLeaf(dir, "rogue-ca", "rogue-client", client_ext, &p.error);
  if (!ok) return p;
  p.ca_cert = dir / "ca.pem";
  p.server_cert = dir / "server.pem";
  p.server_key = dir / "server.key";
  p.client_cert = dir / "client.pem";
  p.client_key = dir / "client.key";
  p.rogue_ca_cert = dir / "rogue-ca.pem";
  p.rogue_client_cert = dir / "rogue-client.pem";
  p.rogue_client_key = dir / "rogue-client.key";
  return p;
}

}  // namespace motiondb::testing
