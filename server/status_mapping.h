// The one place where an engine/storage Status becomes a gRPC status (and where long messages
// are cut). Handlers call ToGrpcStatus exactly once per failed call.
#pragma once

#include <grpcpp/support/status.h>

#include <cstddef>
#include <string>
#include <string_view>

#include "engine/status.h"
#include "proto/grpc_code_name.h"

namespace motiondb::server {

// Longest message sent to a client, in bytes; longer ones are cut at a UTF-8 boundary and end
// in " ... (N bytes truncated)".
inline constexpr std::size_t kMaxStatusMessageBytes = 1024;

grpc::StatusCode ToGrpcCode(StatusCode code);

// Maps the code; the message is Status::ToString() ("LINE:COL: ..." when a location is known),
// prefixed with `context` + ": " when context is non-empty, then truncated.
grpc::Status ToGrpcStatus(const Status& status, std::string_view context = {});

// A gRPC status built here (for errors found in the server layer itself), truncated alike.
grpc::Status GrpcError(grpc::StatusCode code, std::string message);

std::string TruncateMessage(std::string message, std::size_t max_bytes = kMaxStatusMessageBytes);

// GrpcCodeName (proto/grpc_code_name.h) spells codes for the call log.

}  // namespace motiondb::server
