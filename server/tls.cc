#include "server/tls.h"

#include <grpcpp/security/server_credentials.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <fstream>
#include <memory>
#include <sstream>

namespace motiondb::server {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using BioPtr = std::unique_ptr<BIO, BioFree>;
using X509Ptr = std::unique_ptr<X509, X509Free>;
using KeyPtr = std::unique_ptr<EVP_PKEY, KeyFree>;

Result<std::string> ReadPem(const char* key, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgument(std::string(key) + " " + path + ": cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (ss.str().empty()) return InvalidArgument(std::string(key) + " " + path + ": empty file");
  return ss.str();
}

BioPtr MemBio(const std::string& pem) {
  return BioPtr(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
}

X509Ptr FirstCertificate(const std::string& pem) {
  BioPtr bio = MemBio(pem);
  if (!bio) return nullptr;
  return X509Ptr(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
}

KeyPtr PrivateKey(const std::string& pem) {
  BioPtr bio = MemBio(pem);
  if (!bio) return nullptr;
  // No passphrase callback: an encrypted key is refused rather than prompting on a terminal.
  return KeyPtr(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, const_cast<char*>("")));
}

}  // namespace

bool TlsEnabled(const ServerConfig& config) {
  return !config.tls_cert.empty() && !config.tls_key.empty();
}

Result<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const ServerConfig& config) {
  if (config.tls_cert.empty() != config.tls_key.empty()) {
    return InvalidArgument(config.tls_cert.empty()
                               ? "tls_key is set but tls_cert is not: TLS needs both"
                               : "tls_cert is set but tls_key is not: TLS needs both");
  }
  if (!TlsEnabled(config)) {
    if (!config.tls_client_ca.empty()) {
      return InvalidArgument(
          "tls_client_ca is set without tls_cert and tls_key: mutual TLS "
          "needs the server's own certificate too");
    }
    return grpc::InsecureServerCredentials();
  }
  auto cert = ReadPem("tls_cert", config.tls_cert);
  if (!cert.ok()) return cert.status();
  auto key = ReadPem("tls_key", config.tls_key);
  if (!key.ok()) return key.status();
  X509Ptr x509 = FirstCertificate(*cert);
  if (!x509) {
    return InvalidArgument("tls_cert " + config.tls_cert + ": no PEM certificate in the file");
  }
  KeyPtr pkey = PrivateKey(*key);
  ERR_clear_error();  // the messages above are ours; do not leave OpenSSL's queue to others
  if (!pkey) {
    return InvalidArgument("tls_key " + config.tls_key +
                           ": no unencrypted PEM private key in the file");
  }
  if (X509_check_private_key(x509.get(), pkey.get()) != 1) {
    ERR_clear_error();
    return InvalidArgument("tls_key " + config.tls_key + " does not match the certificate in " +
                           config.tls_cert);
  }

  grpc::SslServerCredentialsOptions options;
  options.pem_key_cert_pairs.push_back({*key, *cert});
  if (!config.tls_client_ca.empty()) {
    auto ca = ReadPem("tls_client_ca", config.tls_client_ca);
    if (!ca.ok()) return ca.status();
    if (!FirstCertificate(*ca)) {
      ERR_clear_error();
      return InvalidArgument("tls_client_ca " + config.tls_client_ca +
                             ": no PEM certificate in the file");
    }
    options.pem_root_certs = *ca;
    options.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  } else {
    options.client_certificate_request = GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE;
  }
  return grpc::SslServerCredentials(options);
}

std::string ListenHost(std::string_view listen) {
  if (!listen.empty() && listen.front() == '[') {
    const auto close = listen.find(']');
    return std::string(listen.substr(1, close == std::string_view::npos ? listen.npos : close - 1));
  }
  const auto colon = listen.rfind(':');
  return std::string(colon == std::string_view::npos ? listen : listen.substr(0, colon));
}

bool IsLoopbackListen(std::string_view listen) {
  if (listen.rfind("unix:", 0) == 0 || listen.rfind("unix-abstract:", 0) == 0) return true;
  const std::string host = ListenHost(listen);
  if (host == "localhost" || host == "::1") return true;
  // 127.0.0.0/8 written as a dotted quad: "127." followed by digits and dots only.
  if (host.rfind("127.", 0) != 0) return false;
  int dots = 0;
  for (char c : host) {
    if (c == '.') {
      ++dots;
    } else if (c < '0' || c > '9') {
      return false;
    }
  }
  return dots == 3;
}

Status CheckListenPolicy(const ServerConfig& config) {
  if (IsLoopbackListen(config.listen) || config.insecure) return Status::Ok();
  const bool tls = TlsEnabled(config);
  const bool tokens = !config.tokens_file.empty();
  if (tls && tokens) return Status::Ok();
  std::string missing = !tls && !tokens ? "TLS (tls_cert, tls_key) and tokens (tokens_file)"
                        : !tls          ? "TLS (tls_cert, tls_key)"
                                        : "tokens (tokens_file)";
  return FailedPrecondition("refusing to listen on non-loopback address " + config.listen +
                            " without " + missing +
                            "; set them, listen on 127.0.0.1, or pass --insecure to serve "
                            "anyway");
}

std::string InsecureListenWarning(const ServerConfig& config) {
  if (!config.insecure || IsLoopbackListen(config.listen)) return std::string();
  const bool tls = TlsEnabled(config);
  const bool tokens = !config.tokens_file.empty();
  if (tls && tokens) return std::string();
  return std::string("--insecure: serving on non-loopback address ") + config.listen +
         (tls ? "" : " without TLS (traffic in plaintext)") +
         (tokens ? "" : " without tokens (anyone who can connect may read, write and delete)");
}

}  // namespace motiondb::server
