// Transport security for motiondbd's listening port: TLS from PEM files, optional mutual TLS,
// and the listening policy (README "Security").
#pragma once

#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>
#include <string_view>

#include "engine/status.h"
#include "server/config.h"

namespace motiondb::server {

// True when the config turns TLS on (tls_cert and tls_key both set).
bool TlsEnabled(const ServerConfig& config);

// The listening port's credentials. Without TLS settings: insecure (plaintext). With tls_cert
// and tls_key: TLS with that certificate chain and key (checked to belong together); with
// tls_client_ca as well: clients must present a certificate signed by that CA (mutual TLS).
// kInvalidArgument naming the key and path when only one of tls_cert/tls_key is set,
// tls_client_ca is set without them, a file cannot be read, holds no PEM certificate/key, or
// the key does not match the certificate.
Result<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const ServerConfig& config);

// The host part of "host:port" ("[::1]:50051" -> "::1").
std::string ListenHost(std::string_view listen);
// True for 127.0.0.0/8, ::1, "localhost" and unix sockets (unix:, unix-abstract:).
bool IsLoopbackListen(std::string_view listen);

// The listening policy: a non-loopback address needs TLS and tokens, unless insecure is set.
// kFailedPrecondition saying what is missing and how to fix it. Ok for loopback, for TLS plus
// tokens, and for insecure (the caller logs a warning then: see InsecureListenWarning).
Status CheckListenPolicy(const ServerConfig& config);
// The warning to log when the policy was waived by insecure; empty when nothing was waived.
std::string InsecureListenWarning(const ServerConfig& config);

}  // namespace motiondb::server
