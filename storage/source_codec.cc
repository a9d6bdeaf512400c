#include "storage/source_codec.h"

#include <zstd.h>

#include <memory>

namespace motiondb {

namespace {

// Level 1: on the corpus ~3.9x at ~425 MB/s; levels 2-3 compress less on small clips and
// are 1.3-1.6x slower (BENCHMARKS.md).
constexpr int kZstdLevel = 1;

struct CCtxFree {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxFree {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

Status Corrupt(std::string_view clip_id, const std::string& what) {
  return Internal("corrupt stored source of clip " + std::string(clip_id) + ": " + what);
}

}  // namespace

struct SourceEncoder::Context {
  std::unique_ptr<ZSTD_CCtx, CCtxFree> cctx;
};

SourceEncoder::SourceEncoder() = default;
SourceEncoder::~SourceEncoder() = default;

EncodedSource SourceEncoder::Encode(std::string_view source) {
  EncodedSource out;
  if (source.size() < kMinCompressedSourceBytes || source.size() > kMaxCompressedSourceBytes) {
    return out;
  }
  if (!context_) {
    std::unique_ptr<ZSTD_CCtx, CCtxFree> cctx(ZSTD_createCCtx());
    if (!cctx) return out;  // out of memory: store it raw, which is always valid
    // The parameters stick to the context across frames (ZSTD_compress2 resets the session
    // only).
    if (ZSTD_isError(ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_compressionLevel, kZstdLevel)) ||
        ZSTD_isError(ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_checksumFlag, 1)) ||
        ZSTD_isError(ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_contentSizeFlag, 1))) {
      return out;
    }
    context_ = std::make_unique<Context>(Context{std::move(cctx)});
  }
  // Worth it only when it saves an eighth; the buffer is sized to that limit, so a clip that
  // does not compress fails fast with dstSize_tooSmall instead of being copied.
  std::string frame(source.size() - source.size() / 8, '\0');
  const std::size_t n = ZSTD_compress2(context_->cctx.get(), frame.data(), frame.size(),
                                       source.data(), source.size());
  if (ZSTD_isError(n)) return out;
  frame.resize(n);
  out.codec = SourceCodec::kZstd;
  out.bytes = std::move(frame);
  return out;
}

EncodedSource EncodeSource(std::string_view source) { return SourceEncoder().Encode(source); }

Result<std::string> DecodeSource(std::string_view stored, std::int64_t byte_size,
                                 std::string_view clip_id) {
  if (byte_size < 0) return Corrupt(clip_id, "negative byte_size");
  // Nothing larger is ever compressed; refusing it also bounds what a damaged row allocates.
  if (static_cast<std::uint64_t>(byte_size) > kMaxCompressedSourceBytes) {
    return Corrupt(clip_id, "a compressed source of " + std::to_string(byte_size) +
                                " bytes (above the compressed-size limit)");
  }
  const unsigned long long content = ZSTD_getFrameContentSize(stored.data(), stored.size());
  if (content == ZSTD_CONTENTSIZE_ERROR || content == ZSTD_CONTENTSIZE_UNKNOWN) {
    return Corrupt(clip_id, "not a zstd frame with a content size");
  }
  if (content != static_cast<unsigned long long>(byte_size)) {
    return Corrupt(clip_id, "zstd frame holds " + std::to_string(content) +
                                " bytes, the clip row says " + std::to_string(byte_size));
  }
  // The frame must be the whole value: trailing bytes mean the row was damaged or spliced.
  const std::size_t frame_size = ZSTD_findFrameCompressedSize(stored.data(), stored.size());
  if (ZSTD_isError(frame_size) || frame_size != stored.size()) {
    return Corrupt(clip_id, "zstd frame is truncated or has trailing bytes");
  }
  std::unique_ptr<ZSTD_DCtx, DCtxFree> dctx(ZSTD_createDCtx());
  if (!dctx)
    return Internal("out of memory decompressing the source of clip " + std::string(clip_id));
  std::string out(static_cast<std::size_t>(byte_size), '\0');
  const std::size_t n =
      ZSTD_decompressDCtx(dctx.get(), out.data(), out.size(), stored.data(), stored.size());
  if (ZSTD_isError(n)) return Corrupt(clip_id, ZSTD_getErrorName(n));
  if (n != out.size()) return Corrupt(clip_id, "zstd frame decompressed to a wrong size");
  return out;
}

Status CheckSourceCodec(std::int64_t codec, std::string_view clip_id) {
  if (codec == static_cast<std::int64_t>(SourceCodec::kRaw) ||
      codec == static_cast<std::int64_t>(SourceCodec::kZstd)) {
    return Status::Ok();
  }
  return Corrupt(clip_id, "unknown source codec " + std::to_string(codec));
}

}  // namespace motiondb
