#include "client/rpc_client.h"

#include <grpcpp/support/client_interceptor.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace motiondb::cli {

bool NormalizeServerAddress(const std::string& in, std::string* out, std::string* error) {
  for (const char* scheme : {"http://", "https://", "grpc://", "grpcs://"}) {
    if (in.rfind(scheme, 0) == 0) {
      *error = "server address \"" + in + "\": motiondbd speaks gRPC, not a URL; give HOST:PORT, " +
               "e.g. --server 127.0.0.1:50051 (add --tls or --ca-cert FILE for TLS)";
      return false;
    }
  }
  if (in.empty()) {
    *error = "server address is empty; give HOST:PORT, e.g. --server 127.0.0.1:50051";
    return false;
  }
  // unix:PATH, dns:///..., ipv4:/ipv6: targets are gRPC's own syntax: as given.
  for (const char* scheme : {"unix:", "unix-abstract:", "dns:", "ipv4:", "ipv6:"}) {
    if (in.rfind(scheme, 0) == 0) {
      *out = in;
      return true;
    }
  }
  // A host without a port means motiondbd's port, not gRPC's default of 443.
  bool has_port;
  if (in.front() == '[') {
    const auto close = in.find(']');
    has_port = close != std::string::npos && close + 1 < in.size() && in[close + 1] == ':';
  } else {
    const auto colons = std::count(in.begin(), in.end(), ':');
    if (colons > 1) {  // a bare IPv6 address
      *out = "[" + in + "]:" + std::to_string(kDefaultPort);
      return true;
    }
    has_port = colons == 1;
  }
  *out = has_port ? in : in + ":" + std::to_string(kDefaultPort);
  return true;
}

std::string ServerAddress(const GlobalOptions& global) {
  std::string given = global.server;
  if (given.empty()) {
    if (const char* env = std::getenv("MOTIONDB_SERVER"); env && *env) given = env;
  }
  if (given.empty()) return "127.0.0.1:" + std::to_string(kDefaultPort);
  std::string out, error;
  if (!NormalizeServerAddress(given, &out, &error)) std::exit(ReportUsageError(error));
  return out;
}

std::string ShortId(const std::string& id) { return id.substr(0, 12); }

std::string ClipLabel(const std::string& id, const std::string& name) {
  return name.empty() ? ShortId(id) : ShortId(id) + " " + name;
}

namespace {

// The option's value, else the environment variable's, else "".
std::string OptionOrEnv(const std::string& value, const char* env) {
  if (!value.empty()) return value;
  const char* v = std::getenv(env);
  return v != nullptr ? std::string(v) : std::string();
}

bool ReadPemFile(const char* option, const std::string& path, std::string* out,
                 std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = std::string(option) + " " + path + ": cannot be read";
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  *out = ss.str();
  if (out->find("-----BEGIN ") == std::string::npos) {
    *error = std::string(option) + " " + path + ": not a PEM file";
    return false;
  }
  return true;
}

// Adds "authorization: Bearer <token>" to every call's metadata. An interceptor rather than
// call credentials because gRPC sends call credentials only over TLS, and tokens are also
// accepted on plaintext loopback.
class BearerInterceptor : public grpc::experimental::Interceptor {
 public:
  explicit BearerInterceptor(const std::string* value) : value_(value) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->insert({"authorization", *value_});
    }
    methods->Proceed();
  }

 private:
  const std::string* value_;
};

class BearerInterceptorFactory : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit BearerInterceptorFactory(std::string token) : value_("Bearer " + std::move(token)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new BearerInterceptor(&value_);  // gRPC owns and deletes it
  }

 private:
  std::string value_;  // lives as long as the channel, which owns the factory
};

bool IsMetadataValue(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
}

}  // namespace

std::string BearerToken(const GlobalOptions& global) {
  return OptionOrEnv(global.token, "MOTIONDB_TOKEN");
}

bool MakeChannelCredentials(const GlobalOptions& global,
                            std::shared_ptr<grpc::ChannelCredentials>* credentials,
                            std::string* error) {
  const std::string ca = OptionOrEnv(global.ca_cert, "MOTIONDB_CA_CERT");
  const std::string cert = OptionOrEnv(global.client_cert, "MOTIONDB_CLIENT_CERT");
  const std::string key = OptionOrEnv(global.client_key, "MOTIONDB_CLIENT_KEY");
  if (cert.empty() != key.empty()) {
    *error = cert.empty() ? "--client-key needs --client-cert (mutual TLS takes both)"
                          : "--client-cert needs --client-key (mutual TLS takes both)";
    return false;
  }
  if (!global.tls && ca.empty() && cert.empty()) {
    *credentials = grpc::InsecureChannelCredentials();
    return true;
  }
  grpc::SslCredentialsOptions options;
  if (!ca.empty() && !ReadPemFile("--ca-cert", ca, &options.pem_root_certs, error)) return false;
  if (!cert.empty()) {
    if (!ReadPemFile("--client-cert", cert, &options.pem_cert_chain, error)) return false;
    if (!ReadPemFile("--client-key", key, &options.pem_private_key, error)) return false;
  }
  *credentials = grpc::SslCredentials(options);
  return true;
}

std::unique_ptr<v1::MotionDb::Stub> MakeStub(const GlobalOptions& global) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);  // the server's caps are the ones that matter
  args.SetMaxSendMessageSize(-1);
  // FindSimilar answers UNAVAILABLE while a large library's candidate index is still loading
  // after a restart; gRPC retries it with backoff (the call's deadline still bounds it all).
  args.SetServiceConfigJSON(R"({"methodConfig":[{
    "name":[{"service":"motiondb.v1.MotionDb","method":"FindSimilar"}],
    "retryPolicy":{"maxAttempts":5,"initialBackoff":"0.5s","maxBackoff":"5s",
                   "backoffMultiplier":2,"retryableStatusCodes":["UNAVAILABLE"]}}]})");
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  std::string error;
  if (!MakeChannelCredentials(global, &credentials, &error)) std::exit(ReportUsageError(error));
  const std::string name = OptionOrEnv(global.tls_server_name, "MOTIONDB_TLS_SERVER_NAME");
  if (!name.empty()) args.SetSslTargetNameOverride(name);
  const std::string token = BearerToken(global);
  if (token.empty()) {
    return v1::MotionDb::NewStub(
        grpc::CreateCustomChannel(ServerAddress(global), credentials, args));
  }
  if (!IsMetadataValue(token)) {
    std::exit(ReportUsageError("--token / MOTIONDB_TOKEN: only printable ASCII is allowed"));
  }
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> factories;
  factories.push_back(std::make_unique<BearerInterceptorFactory>(token));
  return v1::MotionDb::NewStub(grpc::experimental::CreateCustomChannelWithInterceptors(
      ServerAddress(global), credentials, args, std::move(factories)));
}

std::unique_ptr<grpc::ClientContext> MakeContext(std::chrono::seconds timeout) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() + timeout);
  return ctx;
}

int ExitCodeFor(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return 0;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE:
    case grpc::StatusCode::NOT_FOUND:
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::FAILED_PRECONDITION:
      return 2;
    default:
      return 1;
  }
}

std::string DescribeRpcError(const grpc::Status& status, const GlobalOptions& global) {
  std::string out = std::string(GrpcCodeName(status.error_code())) + ": " + status.error_message();
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE) {
    const std::string addr = ServerAddress(global);
    out += " (server " + addr + "); is motiondbd running on " + addr +
           "? Start it with scripts/serve.sh (or motiondbd --listen " + addr +
           "), or point --server / MOTIONDB_SERVER at the right address";
  } else if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED &&
             status.error_message().find("onnect") != std::string::npos) {
    out += "; is motiondbd running on " + ServerAddress(global) + "?";
  }
  return out;
}

int ReportRpcError(const grpc::Status& status, const GlobalOptions& global) {
  std::fprintf(stderr, "error: %s\n", DescribeRpcError(status, global).c_str());
  return ExitCodeFor(status.error_code());
}

int ReportUsageError(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 2;
}

bool ParseTags(const std::vector<std::string>& items, std::map<std::string, std::string>* tags,
               std::string* bad) {
  for (const auto& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      *bad = item;
      return false;
    }
    (*tags)[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return true;
}

grpc::Status UploadClip(v1::MotionDb::Stub& stub, const v1::UploadHeader& header,
                        std::string_view bytes, v1::UploadClipResponse* response) {
  auto ctx = MakeContext();
  auto writer = stub.UploadClip(ctx.get(), response);
  v1::UploadClipRequest msg;
  *msg.mutable_header() = header;
  // Said, the size lets the server refuse an oversized clip before its first chunk.
  msg.mutable_header()->set_size_bytes(static_cast<std::int64_t>(bytes.size()));
  bool open = writer->Write(msg);
  for (std::size_t off = 0; open && off < bytes.size(); off += kChunkBytes) {
    const std::string_view chunk = bytes.substr(off, kChunkBytes);
    msg.mutable_chunk()->assign(chunk.data(), chunk.size());  // one buffer for every chunk
    open = writer->Write(msg);
  }
  // When a write fails the server has already answered (e.g. RESOURCE_EXHAUSTED): Finish
  // returns that answer.
  writer->WritesDone();
  return writer->Finish();
}

grpc::Status DownloadClip(v1::MotionDb::Stub& stub, const std::string& id, std::string* bytes,
                          v1::ClipInfo* info) {
  auto ctx = MakeContext();
  v1::DownloadClipRequest req;
  req.set_id(id);
  auto reader = stub.DownloadClip(ctx.get(), req);
  v1::DownloadClipResponse msg;
  bool first = true;
  while (reader->Read(&msg)) {
    if (first && info != nullptr) *info = msg.clip();
    first = false;
    bytes->append(msg.chunk());
  }
  return reader->Finish();
}

nlohmann::json Num(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

nlohmann::json ClipJson(const v1::ClipInfo& c) {
  nlohmann::json tags = nlohmann::json::object();
  for (const auto& [k, v] : c.tags()) tags[k] = v;
  nlohmann::json j = {{"id", c.id()},
                      {"name", c.name()},
                      {"frames", c.frames()},
                      {"frame_time", c.frame_time()},
                      {"duration_seconds", c.duration_seconds()},
                      {"joints", c.joints()},
                      {"channels", c.channels()},
                      {"skeleton_id", c.skeleton_id()},
                      {"size_bytes", c.size_bytes()},
                      {"created_unix_ms", c.created_unix_ms()},
                      {"tags", tags}};
  if (c.has_provenance()) {
    nlohmann::json params = nlohmann::json::object();
    for (const auto& [k, v] : c.provenance().parameters()) params[k] = v;
    j["provenance"] = {{"operation", c.provenance().operation()},
                       {"parent_ids", std::vector<std::string>(c.provenance().parent_ids().begin(),
                                                               c.provenance().parent_ids().end())},
                       {"parameters", params}};
  }
  return j;
}

std::string FormatTable(const std::vector<std::string>& header,
                        const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width(header.size(), 0);
  auto widen = [&](const std::vector<std::string>& row) {
    for (std::size_t i = 0; i < row.size() && i < width.size(); ++i) {
      width[i] = std::max(width[i], row[i].size());
    }
  };
  widen(header);
  for (const auto& r : rows) widen(r);
  std::string out;
  auto emit = [&](const std::vector<std::string>& row) {
    std::string line;
    for (std::size_t i = 0; i < row.size() && i < width.size(); ++i) {
      line += row[i];
      if (i + 1 < row.size()) line += std::string(width[i] - row[i].size() + 2, ' ');
    }
    out += line + "\n";
  };
  emit(header);
  for (const auto& r : rows) emit(r);
  return out;
}

std::string FormatTags(const google::protobuf::Map<std::string, std::string>& tags) {
  std::map<std::string, std::string> sorted(tags.begin(), tags.end());
  std::string out;
  for (const auto& [k, v] : sorted) {
    if (!out.empty()) out += ",";
    out += k + "=" + v;
  }
  return out;
}

std::string FormatDouble(double v, int precision) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream s;
  s << std::setprecision(precision) << std::fixed << v;
  return s.str();
}

}  // namespace motiondb::cli
