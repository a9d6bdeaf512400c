// How request_fuzzer reads its input, shared with make_request_seeds so that seeds and the
// fuzzer agree. Byte 0 picks the RPC (modulo 3); the rest is
//   Upload:      a sequence of [u16 little-endian length][serialized UploadClipRequest]
//   Blend:       one serialized BlendRequest
//   FindSimilar: one serialized FindSimilarRequest
// Clip ids of the form "@N" (N a digit) stand for the N-th clip the fuzzer stored at start-up,
// so that mutated requests reach past the id lookup into Blend and FindSimilar.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace motiondb::fuzz {

enum class Rpc : std::uint8_t { kUpload = 0, kBlend = 1, kFindSimilar = 2 };

inline constexpr std::size_t kMaxFrame = 0xffff;
inline constexpr std::size_t kMaxUploadMessages = 64;

// Splits an Upload payload into its frames; a truncated last frame is dropped.
inline std::vector<std::string_view> SplitFrames(std::string_view payload) {
  std::vector<std::string_view> frames;
  while (payload.size() >= 2 && frames.size() < kMaxUploadMessages) {
    const std::size_t n = static_cast<unsigned char>(payload[0]) |
                          (static_cast<std::size_t>(static_cast<unsigned char>(payload[1])) << 8);
    payload.remove_prefix(2);
    if (n > payload.size()) break;
    frames.push_back(payload.substr(0, n));
    payload.remove_prefix(n);
  }
  return frames;
}

inline void AppendFrame(std::string& out, std::string_view frame) {
  out.push_back(static_cast<char>(frame.size() & 0xff));
  out.push_back(static_cast<char>((frame.size() >> 8) & 0xff));
  out.append(frame);
}

// "@N" -> N, anything else -> nullopt.
inline std::optional<int> PreloadIndex(std::string_view id) {
  if (id.size() == 2 && id[0] == '@' && id[1] >= '0' && id[1] <= '9') return id[1] - '0';
  return std::nullopt;
}

}  // namespace motiondb::fuzz
