#include "server/web_http.h"

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <httplib.h>
#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>
#include <unordered_map>

#include "motiondb/v1/motiondb.grpc.pb.h"
#include "proto/grpc_code_name.h"
#include "server/metrics_http.h"
#include "server/tls.h"

namespace motiondb::server {

namespace {

namespace v1 = ::motiondb::v1;
using Stub = v1::MotionDb::Stub;

constexpr std::size_t kUploadChunkBytes = 1 << 20;
// A browser call that outlives this is cut (the daemon's own caps bound the work anyway).
constexpr auto kCallDeadline = std::chrono::minutes(10);

void SendError(httplib::Response& res, int grpc_code, const std::string& message) {
  res.status = HttpStatusOf(grpc_code);
  res.set_content(
      nlohmann::json{{"code", grpc_code},
                     {"code_name", GrpcCodeName(static_cast<grpc::StatusCode>(grpc_code))},
                     {"message", message}}
          .dump(),
      "application/json");
}

void SendError(httplib::Response& res, const grpc::Status& status) {
  SendError(res, status.error_code(), status.error_message());
}

// The gRPC call's context: the page's bearer token and request id become its metadata, exactly
// as a gRPC client sends them, so the service's checks and call log apply unchanged.
void PrepareContext(const httplib::Request& req, grpc::ClientContext& ctx) {
  if (req.has_header("Authorization")) {
    ctx.AddMetadata("authorization", req.get_header_value("Authorization"));
  }
  if (req.has_header("X-Request-Id")) {
    ctx.AddMetadata("x-request-id", req.get_header_value("X-Request-Id"));
  }
  ctx.set_deadline(std::chrono::system_clock::now() + kCallDeadline);
}

bool ParseJson(const httplib::Request& req, google::protobuf::Message* msg,
               httplib::Response& res) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const std::string body = req.body.empty() ? "{}" : req.body;
  const auto parsed = google::protobuf::util::JsonStringToMessage(body, msg, options);
  if (!parsed.ok()) {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
              "request body is not a " + msg->GetTypeName() + " in JSON: " + parsed.ToString());
    return false;
  }
  return true;
}

std::string ToJson(const google::protobuf::Message& msg) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(msg, &out, options);
  return out;
}

// `body` compressed as gzip (RFC 1952) at zlib's default level; nullopt if zlib fails.
std::optional<std::string> Gzip(std::string_view body) {
  z_stream z{};
  if (deflateInit2(&z, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    return std::nullopt;
  std::string out(deflateBound(&z, static_cast<uLong>(body.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(body.data()));
  z.avail_in = static_cast<uInt>(body.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) return std::nullopt;
  return out;
}

bool AcceptsGzip(const httplib::Request& req) {
  return req.get_header_value("Accept-Encoding").find("gzip") != std::string::npos;
}

// Sends `bytes` as they are, `encoding` ("" or "gzip") naming how they are encoded. httplib
// compresses a text body itself on every request, with brotli at its slowest quality when the
// browser accepts it (1.3 s for three.js's 1.1 MB); a sized content provider is sent untouched.
void SendBytes(httplib::Response& res, std::shared_ptr<const std::string> bytes,
               const std::string& content_type, const std::string& encoding) {
  res.body.clear();
  res.headers.erase("Content-Type");
  res.set_header("Vary", "Accept-Encoding");
  if (!encoding.empty()) res.set_header("Content-Encoding", encoding);
  if (bytes->empty()) {
    res.set_content("", content_type.c_str());
    return;
  }
  const std::size_t size = bytes->size();
  res.set_content_provider(
      size, content_type.c_str(),
      [bytes = std::move(bytes)](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        return sink.write(bytes->data() + offset, length);
      });
}

// A JSON answer, gzip-compressed when the browser accepts it and it is worth it.
void SendJson(const httplib::Request& req, httplib::Response& res, std::string json) {
  constexpr std::size_t kCompressFrom = 1024;
  if (json.size() >= kCompressFrom && AcceptsGzip(req)) {
    if (std::optional<std::string> gz = Gzip(json)) {
      return SendBytes(res, std::make_shared<const std::string>(std::move(*gz)), "application/json",
                       "gzip");
    }
  }
  SendBytes(res, std::make_shared<const std::string>(std::move(json)), "application/json", "");
}

// The pages and three.js as httplib's mount points read them, with an ETag (a hash of the
// bytes) so that a browser's revalidation (Cache-Control: no-cache) is answered 304 without
// the bytes, and compressed once per version of a file rather than on every request. The
// file is still read on every request, so pages edited under web_root are served at once.
class StaticFiles {
 public:
  void Serve(const httplib::Request& req, httplib::Response& res) {
    const std::string content_type = res.get_header_value("Content-Type");
    const std::string etag = "\"" + std::to_string(res.body.size()) + "-" +
                             std::to_string(std::hash<std::string_view>{}(res.body)) + "\"";
    res.set_header("ETag", etag);
    if (req.get_header_value("If-None-Match") == etag) {
      res.status = 304;
      res.body.clear();
      return;
    }
    if (!AcceptsGzip(req)) {
      return SendBytes(res, std::make_shared<const std::string>(std::move(res.body)), content_type,
                       "");
    }
    std::shared_ptr<const std::string> gz = Compressed(req.path, etag, res.body);
    if (!gz) {
      return SendBytes(res, std::make_shared<const std::string>(std::move(res.body)), content_type,
                       "");
    }
    SendBytes(res, std::move(gz), content_type, "gzip");
  }

 private:
  // The gzip of `body`, served at `path` as version `etag`: made once per version.
  std::shared_ptr<const std::string> Compressed(const std::string& path, const std::string& etag,
                                                std::string_view body) {
    {
      std::lock_guard lock(mu_);
      auto it = gzipped_.find(path);
      if (it != gzipped_.end() && it->second.etag == etag) return it->second.bytes;
    }
    std::optional<std::string> gz = Gzip(body);
    if (!gz) return nullptr;
    auto bytes = std::make_shared<const std::string>(std::move(*gz));
    std::lock_guard lock(mu_);
    gzipped_[path] = {etag, bytes};
    return bytes;
  }

  struct Version {
    std::string etag;
    std::shared_ptr<const std::string> bytes;
  };
  std::mutex mu_;
  std::unordered_map<std::string, Version> gzipped_;  // GUARDED_BY(mu_): by request path
};

template <typename Request, typename Response>
using UnaryMethod = grpc::Status (Stub::*)(grpc::ClientContext*, const Request&, Response*);

// POST /api/v1/<name>: the JSON request, the stub's unary call, the JSON response.
template <typename Request, typename Response>
void AddUnary(httplib::Server& http, std::shared_ptr<Stub> stub, const std::string& name,
              UnaryMethod<Request, Response> method) {
  http.Post("/api/v1/" + name, [stub, method](const httplib::Request& req, httplib::Response& res) {
    Request request;
    if (!ParseJson(req, &request, res)) return;
    grpc::ClientContext ctx;
    PrepareContext(req, ctx);
    Response response;
    const grpc::Status status = ((*stub).*method)(&ctx, request, &response);
    if (!status.ok()) return SendError(res, status);
    SendJson(req, res, ToJson(response));
  });
}

// GetPoses answers binary: the positions are most of the bytes, and a Float32Array over them
// costs the page nothing to decode.
void AddGetPoses(httplib::Server& http, std::shared_ptr<Stub> stub) {
  http.Post("/api/v1/GetPoses", [stub](const httplib::Request& req, httplib::Response& res) {
    v1::GetPosesRequest request;
    if (!ParseJson(req, &request, res)) return;
    grpc::ClientContext ctx;
    PrepareContext(req, ctx);
    v1::GetPosesResponse response;
    const grpc::Status status = stub->GetPoses(&ctx, request, &response);
    if (!status.ok()) return SendError(res, status);
    std::string positions;
    positions.swap(*response.mutable_positions());
    std::string meta = ToJson(response);
    meta.append((4 - meta.size() % 4) % 4, ' ');  // the floats start 4-byte aligned
    std::string body;
    body.reserve(4 + meta.size() + positions.size());
    const std::uint32_t n = static_cast<std::uint32_t>(meta.size());
    const unsigned char len[4] = {static_cast<unsigned char>(n), static_cast<unsigned char>(n >> 8),
                                  static_cast<unsigned char>(n >> 16),
                                  static_cast<unsigned char>(n >> 24)};
    body.append(reinterpret_cast<const char*>(len), 4);
    body += meta;
    body += positions;
    res.set_content(std::move(body), "application/octet-stream");
  });
}

// POST /api/v1/UploadClip?name=N&tag=K=V: the body streamed into UploadClip in 1 MiB chunks
// as it arrives (never whole in memory here).
void AddUploadClip(httplib::Server& http, std::shared_ptr<Stub> stub) {
  http.Post("/api/v1/UploadClip", [stub](const httplib::Request& req, httplib::Response& res,
                                         const httplib::ContentReader& content) {
    v1::UploadClipRequest header;
    header.mutable_header()->set_name(req.get_param_value("name"));
    const std::size_t tags = req.get_param_value_count("tag");
    for (std::size_t i = 0; i < tags; ++i) {
      const std::string kv = req.get_param_value("tag", i);
      const std::size_t eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) {
        return SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
                         "tag '" + kv + "': expected KEY=VALUE");
      }
      (*header.mutable_header()->mutable_tags())[kv.substr(0, eq)] = kv.substr(eq + 1);
    }
    // The body's length, when the request states it, lets the daemon refuse an oversized clip
    // before its first chunk.
    if (req.has_header("Content-Length") && !req.has_header("Content-Encoding")) {
      std::int64_t length = 0;
      const std::string value = req.get_header_value("Content-Length");
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), length);
      if (ec == std::errc() && end == value.data() + value.size() && length > 0) {
        header.mutable_header()->set_size_bytes(length);
      }
    }
    grpc::ClientContext ctx;
    PrepareContext(req, ctx);
    v1::UploadClipResponse response;
    auto writer = stub->UploadClip(&ctx, &response);
    bool open = writer->Write(header);
    std::string buffer;
    const auto flush = [&] {
      if (buffer.empty() || !open) return;
      v1::UploadClipRequest chunk;
      chunk.set_chunk(std::move(buffer));
      buffer.clear();
      open = writer->Write(chunk);
    };
    content([&](const char* data, std::size_t size) {
      buffer.append(data, size);
      if (buffer.size() >= kUploadChunkBytes) flush();
      return open;  // a refused call (token, size cap) stops reading the body
    });
    flush();
    writer->WritesDone();
    const grpc::Status status = writer->Finish();
    if (!status.ok()) return SendError(res, status);
    res.set_content(ToJson(response), "application/json");
  });
}

// GET /api/v1/DownloadClip?id=ID: the BVH bytes streamed out as DownloadClip sends them.
void AddDownloadClip(httplib::Server& http, std::shared_ptr<Stub> stub) {
  http.Get("/api/v1/DownloadClip", [stub](const httplib::Request& req, httplib::Response& res) {
    struct Call {
      grpc::ClientContext ctx;
      std::unique_ptr<grpc::ClientReader<v1::DownloadClipResponse>> reader;
    };
    auto call = std::make_shared<Call>();
    PrepareContext(req, call->ctx);
    v1::DownloadClipRequest request;
    request.set_id(req.get_param_value("id"));  // a clip handle is resolved by the service
    call->reader = stub->DownloadClip(&call->ctx, request);
    v1::DownloadClipResponse first;
    if (!call->reader->Read(&first)) return SendError(res, call->reader->Finish());
    std::string file = first.clip().name();
    for (char& c : file) {
      if (c == '"' || c == '\\' || c == '/' || static_cast<unsigned char>(c) < 0x20) c = '_';
    }
    if (file.size() < 4 || file.compare(file.size() - 4, 4, ".bvh") != 0) file += ".bvh";
    res.set_header("Content-Disposition", "attachment; filename=\"" + file + "\"");
    auto pending = std::make_shared<std::string>(std::move(*first.mutable_chunk()));
    res.set_chunked_content_provider("application/octet-stream",
                                     [call, pending](std::size_t, httplib::DataSink& sink) {
                                       if (!pending->empty()) {
                                         sink.write(pending->data(), pending->size());
                                         pending->clear();
                                         return true;
                                       }
                                       v1::DownloadClipResponse msg;
                                       if (call->reader->Read(&msg)) {
                                         sink.write(msg.chunk().data(), msg.chunk().size());
                                         return true;
                                       }
                                       // A failure after the headers cannot change the status: the
                                       // stream ends short.
                                       if (call->reader->Finish().ok()) sink.done();
                                       return false;
                                     });
  });
}

}  // namespace

int HttpStatusOf(int grpc_code) {
  switch (static_cast<grpc::StatusCode>(grpc_code)) {
    case grpc::StatusCode::OK:
      return 200;
    case grpc::StatusCode::CANCELLED:
      return 499;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::OUT_OF_RANGE:
      return 400;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return 504;
    case grpc::StatusCode::NOT_FOUND:
      return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::ABORTED:
      return 409;
    case grpc::StatusCode::PERMISSION_DENIED:
      return 403;
    case grpc::StatusCode::UNAUTHENTICATED:
      return 401;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return 429;
    case grpc::StatusCode::UNIMPLEMENTED:
      return 501;
    case grpc::StatusCode::UNAVAILABLE:
      return 503;
    default:
      return 500;
  }
}

std::string DefaultWebRoot() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "share/motiondb/web";
  return (exe.parent_path().parent_path() / "share" / "motiondb" / "web").string();
}

Result<std::unique_ptr<WebHttpServer>> WebHttpServer::Start(
    const ServerConfig& config, std::shared_ptr<grpc::Channel> channel) {
  // The gRPC port's policy, applied to this address: non-loopback needs TLS and tokens.
  ServerConfig as_listen = config;
  as_listen.listen = config.web_listen;
  if (Status policy = CheckListenPolicy(as_listen); !policy.ok()) {
    return FailedPrecondition("web_listen: " + policy.message());
  }
  std::string host;
  int port = 0;
  if (Status st = SplitHostPort(config.web_listen, &host, &port); !st.ok()) {
    std::string m = st.message();
    if (m.rfind("metrics_listen", 0) == 0) m.replace(0, 14, "web_listen");
    return InvalidArgument(m);
  }
  const std::string root = config.web_root.empty() ? DefaultWebRoot() : config.web_root;
  if (!std::filesystem::is_regular_file(std::filesystem::path(root) / "index.html")) {
    return InvalidArgument("web_root '" + root +
                           "' has no index.html (set web_root to the folder of the pages)");
  }

  std::unique_ptr<WebHttpServer> s(new WebHttpServer());
  if (TlsEnabled(config)) {
    auto tls = std::make_unique<httplib::SSLServer>(
        config.tls_cert.c_str(), config.tls_key.c_str(),
        config.tls_client_ca.empty() ? nullptr : config.tls_client_ca.c_str());
    if (!tls->is_valid()) {
      return InvalidArgument("web_listen: cannot use tls_cert " + config.tls_cert +
                             " and tls_key " + config.tls_key);
    }
    s->http_ = std::move(tls);
  } else {
    s->http_ = std::make_unique<httplib::Server>();
  }
  httplib::Server& http = *s->http_;
  http.set_payload_max_length(static_cast<std::size_t>(
      std::max(config.max_clip_bytes, 2 * config.max_message_bytes) + (1 << 20)));
  http.set_file_extension_and_mimetype_mapping("js", "text/javascript");
  // Nothing from other origins: no scripts, frames or connections (three.js is served here).
  http.set_default_headers({{"X-Content-Type-Options", "nosniff"},
                            {"Referrer-Policy", "no-referrer"},
                            {"Cache-Control", "no-cache"},
                            {"Content-Security-Policy",
                             "default-src 'self'; img-src 'self' data: blob:; "
                             "style-src 'self'; frame-ancestors 'none'"}});
  if (!config.web_three_root.empty()) http.set_mount_point("/three", config.web_three_root);
  http.set_mount_point("/", root);
  http.set_file_request_handler(
      [files = std::make_shared<StaticFiles>()](
          const httplib::Request& req, httplib::Response& res) { files->Serve(req, res); });

  s->channel_ = std::move(channel);
  auto stub = std::make_shared<Stub>(s->channel_);
  AddUnary(http, stub, "GetClip", &Stub::GetClip);
  AddUnary(http, stub, "ListClips", &Stub::ListClips);
  AddUnary(http, stub, "DeleteClip", &Stub::DeleteClip);
  AddUnary(http, stub, "RecommendEdits", &Stub::RecommendEdits);
  AddUnary(http, stub, "FindSimilar", &Stub::FindSimilar);
  AddUnary(http, stub, "Blend", &Stub::Blend);
  AddUnary(http, stub, "GetStats", &Stub::GetStats);
  AddGetPoses(http, stub);
  AddUploadClip(http, stub);
  AddDownloadClip(http, stub);
  const auto not_here = [](const httplib::Request& req, httplib::Response& res) {
    SendError(res, grpc::StatusCode::NOT_FOUND,
              req.path + " is not an API method served over HTTP");
  };
  http.Get(R"(/api/.*)", not_here);
  http.Post(R"(/api/.*)", not_here);

  if (port == 0) {
    port = http.bind_to_any_port(host);
    if (port <= 0) return Unavailable("web_listen: cannot bind " + config.web_listen);
  } else if (!http.bind_to_port(host, port)) {
    return Unavailable("web_listen: cannot bind " + config.web_listen);
  }
  s->host_ = host;
  s->port_ = port;
  s->root_ = root;
  WebHttpServer* self = s.get();
  s->thread_ = std::thread([self] {
    self->http_->listen_after_bind();
    self->stopped_ = true;
  });
  return s;
}

WebHttpServer::~WebHttpServer() {
  // httplib's stop() does nothing before the listening loop has started (a server destroyed
  // right after Start): it is asked again until the loop has ended.
  if (thread_.joinable()) {
    while (!stopped_) {
      http_->stop();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    thread_.join();
  }
}

}  // namespace motiondb::server
