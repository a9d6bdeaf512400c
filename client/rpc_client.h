// What every remote command shares: the channel to motiondbd, how gRPC errors are reported
// (one place: "error: CODE: message" on stderr, exit code 2 for bad input, 1 otherwise),
// streaming a clip up and down, and the JSON / table renderings of ClipInfo.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "client/commands.h"
#include "motiondb/v1/motiondb.grpc.pb.h"
#include "proto/grpc_code_name.h"

namespace motiondb::cli {

namespace v1 = ::motiondb::v1;

inline constexpr int kDefaultPort = 50051;  // motiondbd's default port

// --server, else $MOTIONDB_SERVER, else 127.0.0.1:50051, normalised: a host without a port gets
// :50051 (not gRPC's 443); http:// and other URLs are refused (the process exits 2 with a hint).
std::string ServerAddress(const GlobalOptions& global);
// The normalisation above: false with *error for a URL or an empty address.
bool NormalizeServerAddress(const std::string& in, std::string* out, std::string* error);

// Human output names a clip by the first 12 hex digits of its id (a handle the server accepts
// while it is unique), then its name: "5764cebc1a2b dataset-1_walk_normal_001.bvh".
std::string ShortId(const std::string& id);
std::string ClipLabel(const std::string& id, const std::string& name);
// The channel's credentials from the security options (or their MOTIONDB_* variables):
// plaintext unless --ca-cert, --client-cert or --tls is given; TLS verifying the server with
// --ca-cert (else the system's roots); a client certificate for mutual TLS with --client-cert
// and --client-key (both or neither). false with *error naming the option and file otherwise.
bool MakeChannelCredentials(const GlobalOptions& global,
                            std::shared_ptr<grpc::ChannelCredentials>* credentials,
                            std::string* error);
// The bearer token: --token, else $MOTIONDB_TOKEN, else empty (no authorization sent).
std::string BearerToken(const GlobalOptions& global);
// A stub with no client-side message cap, on a channel secured as MakeChannelCredentials says,
// sending the bearer token (if any) on every call. Bad security options print
// "error: ..." and exit the process with code 2 (they are command-line input errors).
std::unique_ptr<v1::MotionDb::Stub> MakeStub(const GlobalOptions& global);
// A context with a deadline (seconds from now); calls fail DEADLINE_EXCEEDED past it.
std::unique_ptr<grpc::ClientContext> MakeContext(
    std::chrono::seconds timeout = std::chrono::seconds(600));

// 2 for codes that mean the request itself is wrong (INVALID_ARGUMENT, OUT_OF_RANGE,
// NOT_FOUND, ALREADY_EXISTS, FAILED_PRECONDITION), 1 for the rest (the server or the network).
int ExitCodeFor(grpc::StatusCode code);
// "CODE: message"; for UNAVAILABLE also the address tried.
std::string DescribeRpcError(const grpc::Status& status, const GlobalOptions& global);
// Prints "error: " + DescribeRpcError to stderr and returns ExitCodeFor(code).
int ReportRpcError(const grpc::Status& status, const GlobalOptions& global);
// Prints "error: message" to stderr and returns 2 (bad command-line input).
int ReportUsageError(const std::string& message);

// "K=V" pairs into a map; false (with the bad item in *bad) when an item has no '='.
bool ParseTags(const std::vector<std::string>& items, std::map<std::string, std::string>* tags,
               std::string* bad);

inline constexpr std::size_t kChunkBytes = 1 << 20;  // 1 MiB per streamed message

// Streams a header and then `bytes` in kChunkBytes chunks (UploadClip).
grpc::Status UploadClip(v1::MotionDb::Stub& stub, const v1::UploadHeader& header,
                        std::string_view bytes, v1::UploadClipResponse* response);
// Streams a stored clip's bytes into *bytes (DownloadClip).
grpc::Status DownloadClip(v1::MotionDb::Stub& stub, const std::string& id, std::string* bytes,
                          v1::ClipInfo* info);

// Stable JSON for scripts: {id, name, frames, frame_time, duration_seconds, joints, channels,
// skeleton_id, size_bytes, created_unix_ms, tags, provenance?}.
nlohmann::json ClipJson(const v1::ClipInfo& clip);
// A number for JSON: infinities become null (JSON has no infinity).
nlohmann::json Num(double v);

// A plain text table: a header row and rows, columns padded to their widest cell.
std::string FormatTable(const std::vector<std::string>& header,
                        const std::vector<std::vector<std::string>>& rows);
std::string FormatTags(const google::protobuf::Map<std::string, std::string>& tags);
std::string FormatDouble(double v, int precision = 4);

}  // namespace motiondb::cli
