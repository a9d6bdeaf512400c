// The canonical upper-case name of a gRPC status code ("INVALID_ARGUMENT"), shared by the
// server's call log and the client's error messages so both spell codes the same way.
#pragma once

#include <grpcpp/support/status.h>

namespace motiondb {

const char* GrpcCodeName(grpc::StatusCode code);

}  // namespace motiondb
