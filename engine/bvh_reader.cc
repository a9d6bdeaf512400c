#include "engine/bvh_reader.h"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <numeric>
#include <string>
#include <system_error>
#include <unordered_map>
#include <vector>

#include "engine/bvh_lexer.h"
#include "engine/large_buffer.h"
#include "engine/numeric_limits.h"

namespace motiondb {
namespace {

constexpr std::string_view kChannelNames[6] = {"Xposition", "Yposition", "Zposition",
                                               "Xrotation", "Yrotation", "Zrotation"};
constexpr std::string_view kChannelList =
    "Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation";

// The channel type named by `token` (case-insensitive), or -1.
int ChannelIndex(std::string_view token) {
  for (int i = 0; i < 6; ++i) {
    if (EqualsIgnoreCase(token, kChannelNames[i])) return i;
  }
  return -1;
}

bool IsKeyword(const BvhToken& t, std::string_view keyword) {
  return EqualsIgnoreCase(t.text, keyword);
}

// Reads a non-negative decimal integer made only of digits; false if it is anything else or
// does not fit in long long.
bool ParseCount(std::string_view token, long long* out) {
  if (token.empty() || token.size() > 18) return false;
  long long v = 0;
  for (char c : token) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  *out = v;
  return true;
}

bool LooksLikeNanOrInf(std::string_view t) {
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) t.remove_prefix(1);
  if (t.size() < 3) return false;
  return EqualsIgnoreCase(t.substr(0, 3), "nan") || EqualsIgnoreCase(t.substr(0, 3), "inf");
}

// One open block while reading the hierarchy.
struct OpenBlock {
  int joint = -1;         // the joint, or for an End Site the joint that owns it
  bool end_site = false;  // an End Site block
  bool seen_offset = false;
  bool seen_channels = false;
  bool seen_child = false;
};

// Gives the pages of a mapped input back as the rows are read (mapped_file.h), every
// kReleaseBytes; does nothing for an input in memory.
class Releaser {
 public:
  Releaser(const MappedFile* file, const char* from) : file_(file), from_(from) {}
  void Passed(const char* at) {
    if (file_ != nullptr && at - from_ >= kReleaseBytes) {
      file_->Release(from_, at);
      from_ = at;
    }
  }
  // At the end of a stretch of rows: the rest up to `at` too.
  void Done(const char* at) {
    if (file_ != nullptr) file_->Release(from_, at);
  }
  static constexpr std::ptrdiff_t kReleaseBytes = std::ptrdiff_t{8} << 20;

 private:
  const MappedFile* file_;
  const char* from_;
};

class Parser {
 public:
  Parser(std::string_view text, const BvhLimits& limits, const Parallelism& parallel,
         const MappedFile* mapped, MotionSpill* spill)
      : lex_(text), limits_(limits), parallel_(parallel), mapped_(mapped), spill_(spill) {}

  Result<Clip> Run() {
    MOTIONDB_RETURN_IF_ERROR(ParseHierarchy());
    MOTIONDB_RETURN_IF_ERROR(ParseMotion());
    return std::move(clip_);
  }

 private:
  static Status Invalid(SourceLocation where, std::string message) {
    return Status(StatusCode::kInvalidArgument, where, std::move(message));
  }
  static Status Exhausted(SourceLocation where, std::string message) {
    return Status(StatusCode::kResourceExhausted, where, std::move(message));
  }

  // "expected <what>, found <token>", pointing at a NUL byte when the token holds one.
  static Status Expected(const BvhToken& t, std::string_view what) {
    if (const auto nul = t.text.find('\0'); nul != std::string_view::npos) {
      return Invalid({t.where.line, t.where.column + static_cast<int>(nul)},
                     "expected " + std::string(what) + ", found a NUL byte");
    }
    return Invalid(t.where, "expected " + std::string(what) + ", found " + DescribeToken(t.text));
  }

  static Status NumberError(const BvhToken& t, std::string_view what) {
    if (LooksLikeNanOrInf(t.text)) {
      return Invalid(t.where, "expected " + std::string(what) + ", found " + DescribeToken(t.text) +
                                  " (NaN and infinity are not allowed)");
    }
    return Expected(t, what);
  }

  std::string JointLabel(int joint) const { return "'" + clip_.skeleton.joints[joint].name + "'"; }

  Status CheckName(const BvhToken& t) const {
    const std::string_view name = t.text;
    if (name.size() > limits_.max_name_bytes) {
      return Exhausted(t.where, "joint name is " + std::to_string(name.size()) +
                                    " bytes, the limit is " +
                                    std::to_string(limits_.max_name_bytes));
    }
    std::size_t i = 0;
    while (i < name.size()) {
      const auto c = static_cast<unsigned char>(name[i]);
      const SourceLocation at{t.where.line, t.where.column + static_cast<int>(i)};
      if (c == 0) return Invalid(at, "joint name contains a NUL byte");
      if (c < 0x20 || c == 0x7F) {
        return Invalid(at, "joint name contains the control byte " +
                               DescribeToken(name.substr(i, 1)) + ", expected printable text");
      }
      if (c < 0x80) {
        ++i;
        continue;
      }
      // UTF-8: the length from the lead byte, then continuation bytes, no overlongs, no
      // surrogates, nothing above U+10FFFF, no C1 control characters.
      int len = 0;
      unsigned cp = 0;
      if (c >= 0xC2 && c <= 0xDF) {
        len = 2;
        cp = c & 0x1F;
      } else if (c >= 0xE0 && c <= 0xEF) {
        len = 3;
        cp = c & 0x0F;
      } else if (c >= 0xF0 && c <= 0xF4) {
        len = 4;
        cp = c & 0x07;
      }
      bool ok = len > 0 && i + len <= name.size();
      for (int k = 1; ok && k < len; ++k) {
        const auto cc = static_cast<unsigned char>(name[i + k]);
        if ((cc & 0xC0) != 0x80) ok = false;
        cp = (cp << 6) | (cc & 0x3F);
      }
      if (ok) {
        if ((len == 3 && cp < 0x800) || (len == 4 && (cp < 0x10000 || cp > 0x10FFFF)) ||
            (cp >= 0xD800 && cp <= 0xDFFF)) {
          ok = false;
        }
      }
      if (!ok) {
        return Invalid(
            at, "joint name is not valid UTF-8 (byte " + DescribeToken(name.substr(i, 1)) + ")");
      }
      if (cp >= 0x80 && cp <= 0x9F) {
        return Invalid(at, "joint name contains a control character, expected printable text");
      }
      i += static_cast<std::size_t>(len);
    }
    return Status::Ok();
  }

  Status ParseOffset(Vec3* out) {
    static constexpr std::string_view kWhat[3] = {"a number for the OFFSET's x",
                                                  "a number for the OFFSET's y",
                                                  "a number for the OFFSET's z"};
    static constexpr const char* kAxis[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      const BvhToken t = lex_.Next();
      if (!ParseBvhNumber(t.text, &(*out)[k])) return NumberError(t, kWhat[k]);
      if (!IsAcceptedValue((*out)[k])) {
        return Invalid(t.where, std::string("OFFSET ") + kAxis[k] + " " + DescribeToken(t.text) +
                                    " is outside " + AcceptedValueRange());
      }
    }
    return Status::Ok();
  }

  // After the CHANNELS keyword `kw` of `joint`.
  Status ParseChannels(const BvhToken& kw, int joint) {
    const BvhToken count_token = lex_.Next();
    long long count = -1;
    if (!ParseCount(count_token.text, &count) || count > 6) {
      return Expected(count_token, "a channel count from 0 to 6");
    }
    Skeleton& sk = clip_.skeleton;
    if (sk.channel_count + count > limits_.max_channels) {
      return Exhausted(kw.where, "more than " + std::to_string(limits_.max_channels) +
                                     " channels in the hierarchy (the limit)");
    }
    Joint& j = sk.joints[joint];
    j.first_channel = sk.channel_count;
    bool seen[6] = {};
    for (long long i = 0; i < count; ++i) {
      const BvhToken t = lex_.Next();
      const int c = ChannelIndex(t.text);
      if (c < 0) {
        return Expected(t, "channel name " + std::to_string(i + 1) + " of " +
                               std::to_string(count) + " (" + std::string(kChannelList) + ")");
      }
      if (seen[c]) {
        return Invalid(t.where, "duplicate channel " + std::string(kChannelNames[c]) +
                                    " in joint " + JointLabel(joint) +
                                    ", expected each channel at most once");
      }
      seen[c] = true;
      j.channels.push_back(static_cast<ChannelType>(c));
    }
    sk.channel_count += static_cast<int>(count);
    return Status::Ok();
  }

  // After the ROOT or JOINT keyword `kw`: the name and '{'.
  Status OpenJoint(const BvhToken& kw, int parent) {
    Skeleton& sk = clip_.skeleton;
    const int depth = parent < 0 ? 0 : sk.joints[parent].depth + 1;
    if (depth > limits_.max_depth) {
      return Exhausted(kw.where, "nesting depth " + std::to_string(depth) +
                                     " exceeds the limit of " + std::to_string(limits_.max_depth));
    }
    if (static_cast<long long>(sk.joints.size()) >= limits_.max_joints) {
      return Exhausted(kw.where,
                       "more than " + std::to_string(limits_.max_joints) + " joints (the limit)");
    }
    BvhToken name = lex_.Next();
    if (name.at_end() || name.text == "{" || name.text == "}") {
      return Expected(name, "a joint name after " + std::string(kw.text));
    }
    // A name runs to the end of its line (3ds Max writes "Bip01 L Thigh"), except for a
    // trailing '{'; inner whitespace is kept byte for byte.
    for (;;) {
      lex_.SkipBlanks();
      if (lex_.AtLineEnd() || lex_.PeekTokenText() == "{") break;
      const BvhToken more = lex_.Next();
      name.text = std::string_view(
          name.text.data(),
          static_cast<std::size_t>(more.text.data() + more.text.size() - name.text.data()));
    }
    MOTIONDB_RETURN_IF_ERROR(CheckName(name));
    if (const auto it = names_.find(name.text); it != names_.end()) {
      return Invalid(name.where, "duplicate joint name " + DescribeToken(name.text) +
                                     " (first at line " + std::to_string(it->second.line) +
                                     "), expected unique names");
    }
    const BvhToken brace = lex_.Next();
    if (brace.text != "{") return Expected(brace, "'{' after joint name");
    names_.emplace(name.text, name.where);
    Joint j;
    j.name = std::string(name.text);
    j.parent = parent;
    j.depth = depth;
    j.first_channel = sk.channel_count;
    sk.joints.push_back(std::move(j));
    stack_.push_back(OpenBlock{static_cast<int>(sk.joints.size()) - 1});
    return Status::Ok();
  }

  Status ParseHierarchy() {
    const BvhToken first = lex_.Next();
    if (!IsKeyword(first, "HIERARCHY")) return Expected(first, "'HIERARCHY'");
    Skeleton& sk = clip_.skeleton;
    for (;;) {
      const BvhToken t = lex_.Next();
      if (stack_.empty()) {
        if (IsKeyword(t, "ROOT")) {
          MOTIONDB_RETURN_IF_ERROR(OpenJoint(t, -1));
        } else if (IsKeyword(t, "MOTION") && !sk.joints.empty()) {
          if (sk.channel_count == 0) {
            return Invalid(t.where, "expected at least one channel in the hierarchy before MOTION");
          }
          return Status::Ok();
        } else {
          return Expected(t, sk.joints.empty() ? "'ROOT'" : "'ROOT' or 'MOTION'");
        }
        continue;
      }
      OpenBlock& top = stack_.back();
      if (top.end_site) {
        if (IsKeyword(t, "OFFSET") && !top.seen_offset) {
          MOTIONDB_RETURN_IF_ERROR(ParseOffset(&sk.joints[top.joint].end_sites.back()));
          top.seen_offset = true;
        } else if (t.text == "}" && top.seen_offset) {
          stack_.pop_back();
        } else {
          return Expected(t, top.seen_offset
                                 ? "'}' closing the End Site of joint " + JointLabel(top.joint)
                                 : "'OFFSET' in the End Site of joint " + JointLabel(top.joint));
        }
        continue;
      }
      const int joint = top.joint;
      if (!top.seen_offset) {
        // OFFSET comes first in every joint.
        if (!IsKeyword(t, "OFFSET")) {
          return Expected(t, "'OFFSET' in joint " + JointLabel(joint));
        }
        MOTIONDB_RETURN_IF_ERROR(ParseOffset(&sk.joints[joint].offset));
        top.seen_offset = true;
      } else if (IsKeyword(t, "CHANNELS") && !top.seen_channels && !top.seen_child) {
        top.seen_channels = true;
        MOTIONDB_RETURN_IF_ERROR(ParseChannels(t, joint));
      } else if (IsKeyword(t, "JOINT")) {
        top.seen_child = true;
        MOTIONDB_RETURN_IF_ERROR(OpenJoint(t, joint));
      } else if (IsKeyword(t, "End")) {
        const BvhToken site = lex_.Next();
        if (!IsKeyword(site, "Site")) return Expected(site, "'Site' after 'End'");
        const int depth = sk.joints[joint].depth + 1;
        if (depth > limits_.max_depth) {
          return Exhausted(t.where, "nesting depth " + std::to_string(depth) +
                                        " exceeds the limit of " +
                                        std::to_string(limits_.max_depth));
        }
        const BvhToken brace = lex_.Next();
        if (brace.text != "{") return Expected(brace, "'{' after 'End Site'");
        top.seen_child = true;
        sk.joints[joint].end_sites.push_back(Vec3{0, 0, 0});
        stack_.push_back(OpenBlock{joint, /*end_site=*/true});
      } else if (t.text == "}") {
        stack_.pop_back();
      } else {
        std::string what = top.seen_channels || top.seen_child
                               ? "'JOINT', 'End Site' or '}' in joint "
                               : "'CHANNELS', 'JOINT', 'End Site' or '}' in joint ";
        what += JointLabel(joint);
        Status s = Expected(t, what);
        if (ChannelIndex(t.text) >= 0) {
          return Invalid(s.where(), s.message() + " (more channel names than CHANNELS declares?)");
        }
        return s;
      }
    }
  }

  Status ParseMotion() {
    const BvhToken frames_kw = lex_.Next();
    if (!IsKeyword(frames_kw, "Frames:")) return Expected(frames_kw, "'Frames:'");
    const BvhToken count_token = lex_.Next();
    long long frames = -1;
    if (!ParseCount(count_token.text, &frames)) {
      // A run of digits too long for long long is a size claim, not a syntax error.
      const bool all_digits =
          !count_token.text.empty() && std::all_of(count_token.text.begin(), count_token.text.end(),
                                                   [](char c) { return c >= '0' && c <= '9'; });
      if (all_digits) {
        return Exhausted(count_token.where,
                         "Frames: " + std::string(count_token.text.substr(0, 40)) +
                             " exceeds the limit of " + std::to_string(limits_.max_frames) +
                             " frames");
      }
      return Expected(count_token, "a frame count (a non-negative integer) after 'Frames:'");
    }
    if (frames == 0) {
      return Invalid(count_token.where, "expected at least one frame, found 'Frames: 0'");
    }
    // Motion::frames is an int, whatever the configured cap.
    const long long frame_cap = std::min<long long>(limits_.max_frames, INT_MAX);
    if (frames > frame_cap) {
      return Exhausted(count_token.where, "Frames: " + std::to_string(frames) +
                                              " exceeds the limit of " + std::to_string(frame_cap) +
                                              " frames");
    }
    const long long channels = clip_.skeleton.channel_count;
    if (frames * channels > limits_.max_values) {
      return Exhausted(count_token.where, "Frames: " + std::to_string(frames) + " x " +
                                              std::to_string(channels) +
                                              " channels exceeds the limit of " +
                                              std::to_string(limits_.max_values) + " values");
    }
    if (limits_.admit_values) {
      Status admitted = limits_.admit_values(frames * channels);
      if (!admitted.ok()) return Status(admitted.code(), count_token.where, admitted.message());
    }
    const BvhToken frame_kw = lex_.Next();
    if (!IsKeyword(frame_kw, "Frame")) return Expected(frame_kw, "'Frame Time:'");
    const BvhToken time_kw = lex_.Next();
    if (!IsKeyword(time_kw, "Time:")) return Expected(time_kw, "'Time:' after 'Frame'");
    const BvhToken time_token = lex_.Next();
    double frame_time = 0;
    if (!ParseBvhNumber(time_token.text, &frame_time)) {
      return NumberError(time_token, "a frame time in seconds after 'Frame Time:'");
    }
    if (!(frame_time > 0)) {
      return Invalid(time_token.where,
                     "expected a frame time > 0 seconds, found " + DescribeToken(time_token.text));
    }
    if (!IsAcceptedFrameTime(frame_time)) {
      return Invalid(time_token.where, "frame time " + DescribeToken(time_token.text) +
                                           " is outside " + AcceptedFrameTimeRange());
    }
    Motion& m = clip_.motion;
    m.frame_time = frame_time;
    m.channels = static_cast<int>(channels);
    MOTIONDB_RETURN_IF_ERROR(ParseRows(frames));
    m.frames = static_cast<int>(frames);
    if (spill_ != nullptr) return spill_->Finish(m.frames, m.channels, m.frame_time);
    return Status::Ok();
  }

  // Values left on the current line after a complete frame `frame` (0-based).
  Status ExtraValuesOnLine(long long frame) {
    const SourceLocation where = lex_.Here();
    const int channels = clip_.skeleton.channel_count;
    if (frame < 0) {
      return Expected(BvhToken{lex_.PeekTokenText(), where},
                      "frame 0 on the line after 'Frame Time:'");
    }
    long long extra = 0;
    while (!lex_.AtLineEnd()) {
      lex_.Next();  // the cursor is at a token, so this does not cross a line
      lex_.SkipBlanks();
      ++extra;
    }
    if (extra % channels == 0) {
      return Invalid(where, "two frames on one line: frame " + std::to_string(frame) +
                                " is followed by " + std::to_string(extra) +
                                " more values on its line, expected one frame per line");
    }
    return Invalid(where, "frame " + std::to_string(frame) + " has " +
                              std::to_string(channels + extra) + " values, expected " +
                              std::to_string(channels));
  }

  // Rows of one chunk [begin, end) that starts at a line start (or, for the first chunk, on the
  // line of 'Frame Time:'), exactly `rows` of them, into out. False on anything else: the serial
  // reading then says what is wrong.
  bool ParseChunk(const char* begin, const char* end, bool first, long long rows, int channels,
                  double* out) const {
    BvhLexer lex(std::string_view(begin, static_cast<std::size_t>(end - begin)));
    Releaser releaser(mapped_, begin);
    for (long long r = 0; r < rows; ++r) {
      releaser.Passed(lex.cursor());
      const bool newline = lex.SkipWhitespace();
      if (lex.AtEnd() || (!newline && (first || r > 0))) return false;
      for (int c = 0; c < channels; ++c) {
        if (c > 0) {
          lex.SkipBlanks();
          if (lex.AtLineEnd()) return false;
        }
        double v;
        if (!lex.ParseNumberAt(&v) || !IsAcceptedValue(v)) return false;
        *out++ = v;
      }
    }
    lex.SkipWhitespace();
    releaser.Done(lex.cursor());
    return lex.AtEnd();
  }

  // Lines of [begin, end) ('\n' ends a line) with something other than whitespace on them;
  // for the first chunk, -1 when the line of 'Frame Time:' goes on after it.
  long long CountRows(const char* begin, const char* end, bool first) const {
    long long rows = 0;
    const char* p = begin;
    bool line_of_frame_time = first;
    Releaser releaser(mapped_, begin);
    while (p < end) {
      releaser.Passed(p);
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', end - p));
      const char* line_end = nl ? nl : end;
      const char* q = p;
      while (q < line_end && bvh_detail::IsWhitespace(*q)) ++q;
      if (q < line_end) {
        if (line_of_frame_time) return -1;
        ++rows;
      }
      line_of_frame_time = false;
      p = nl ? nl + 1 : end;
    }
    releaser.Done(end);
    return rows;
  }

  // The rows parsed in chunks on several threads (bvh_reader.h); false, with nothing kept, when
  // the input is not plain rows or is too small to split: the serial reading follows.
  bool ParseRowsInParallel(long long frames) {
    const char* begin = lex_.cursor();
    const char* end = lex_.end();
    const auto bytes = static_cast<std::size_t>(end - begin);
    const std::vector<const char*> cut =
        CutAtLines(begin, end, PieceCount(bytes, parallel_.min_chunk_bytes, parallel_.threads));
    if (cut.size() < 3) return false;  // fewer than two pieces
    std::vector<long long> rows;
    if (!CountPieceRows(cut, /*first=*/true, &rows)) return false;
    const long long total = std::accumulate(rows.begin(), rows.end(), 0LL);
    const int channels = clip_.skeleton.channel_count;
    // As the serial reading: never more values than the bytes could hold (two bytes a value).
    if (total != frames || static_cast<std::size_t>(frames) * channels > bytes / 2 + channels) {
      return false;
    }
    std::vector<double>& values = clip_.motion.values;
    ReserveExactly(static_cast<std::size_t>(frames) * channels);
    values.resize(static_cast<std::size_t>(frames) * channels);
    if (!ParsePieces(cut, /*first=*/true, rows, channels, values.data())) {
      values.clear();
      return false;
    }
    return true;
  }

  // ParseRowsInParallel for a spill: the rows a window of kSpillWindowBytes of text at a time
  // (cut at a line end), each window's rows counted and parsed in pieces on the threads into a
  // buffer that is then written to the spill, so that only a window's values are in memory.
  // False, with the spill emptied, when the pieces do not accept the input as plain rows (the
  // serial reading then says what is wrong); an error when the spill cannot be written.
  Result<bool> ParseRowsInParallelToSpill(long long frames) {
    constexpr std::size_t kSpillWindowBytes = std::size_t{4} << 20;
    const int channels = clip_.skeleton.channel_count;
    const char* p = lex_.cursor();
    const char* const end = lex_.end();
    std::vector<double> buffer;
    std::vector<long long> rows;
    long long total = 0;
    auto give_up = [&]() -> Result<bool> {
      MOTIONDB_RETURN_IF_ERROR(spill_->Reset());
      return false;
    };
    for (bool first = true; p < end; first = false) {
      const char* stop = end;
      if (static_cast<std::size_t>(end - p) > kSpillWindowBytes) {
        const char* from = p + kSpillWindowBytes;
        const char* nl = static_cast<const char*>(std::memchr(from, '\n', end - from));
        if (nl != nullptr) stop = nl + 1;
      }
      const auto bytes = static_cast<std::size_t>(stop - p);
      const std::vector<const char*> cut =
          CutAtLines(p, stop, PieceCount(bytes, parallel_.min_chunk_bytes, parallel_.threads));
      if (!CountPieceRows(cut, first, &rows)) return give_up();
      const long long in_window = std::accumulate(rows.begin(), rows.end(), 0LL);
      total += in_window;
      if (total > frames) return give_up();
      buffer.resize(static_cast<std::size_t>(in_window) * channels);
      if (!ParsePieces(cut, first, rows, channels, buffer.data())) return give_up();
      MOTIONDB_RETURN_IF_ERROR(spill_->Append(buffer));
      p = stop;
    }
    if (total != frames) return give_up();
    return true;
  }

  // [begin, end) cut into at most `pieces` pieces, each starting at a line start (the first at
  // begin): the piece boundaries, begin and end included.
  static std::vector<const char*> CutAtLines(const char* begin, const char* end, int pieces) {
    const auto bytes = static_cast<std::size_t>(end - begin);
    std::vector<const char*> cut = {begin};
    for (int k = 1; k < pieces; ++k) {
      const char* at = begin + bytes / pieces * k;
      if (at <= cut.back()) continue;
      const char* nl = static_cast<const char*>(std::memchr(at, '\n', end - at));
      if (nl == nullptr || nl + 1 >= end) break;
      cut.push_back(nl + 1);
    }
    cut.push_back(end);
    return cut;
  }

  // Each piece's rows (CountRows, on the threads) into *rows; false when a piece is not plain
  // rows. `first`: the first piece starts on the line of 'Frame Time:'.
  bool CountPieceRows(const std::vector<const char*>& cut, bool first,
                      std::vector<long long>* rows) const {
    const int pieces = static_cast<int>(cut.size()) - 1;
    rows->assign(pieces, 0);
    ParallelFor(pieces,
                [&](int k) { (*rows)[k] = CountRows(cut[k], cut[k + 1], first && k == 0); });
    return std::none_of(rows->begin(), rows->end(), [](long long r) { return r < 0; });
  }

  // The pieces' rows (rows[k] in piece k) parsed on the threads into out, in order; false when
  // a piece does not parse as exactly its rows.
  bool ParsePieces(const std::vector<const char*>& cut, bool first,
                   const std::vector<long long>& rows, int channels, double* out) const {
    const int pieces = static_cast<int>(cut.size()) - 1;
    std::vector<char> ok(pieces, 0);
    ParallelFor(pieces, [&](int k) {
      const long long first_row = std::accumulate(rows.begin(), rows.begin() + k, 0LL);
      ok[k] = ParseChunk(cut[k], cut[k + 1], first && k == 0, rows[k], channels,
                         out + static_cast<std::size_t>(first_row) * channels);
    });
    return std::find(ok.begin(), ok.end(), 0) == ok.end();
  }

  // The values array at its final size, before it is touched (large_buffer.h).
  void ReserveExactly(std::size_t values) {
    clip_.motion.values.reserve(values);
    AdviseHugePages(clip_.motion.values.data(), values * sizeof(double));
  }

  // The data rows: one line each, exactly channel_count numbers per line.
  Status ParseRows(long long frames) {
    if (spill_ == nullptr && parallel_.threads > 1 && ParseRowsInParallel(frames)) {
      return Status::Ok();
    }
    if (spill_ != nullptr && parallel_.threads > 1) {
      MOTIONDB_ASSIGN_OR_RETURN(const bool parsed, ParseRowsInParallelToSpill(frames));
      if (parsed) return Status::Ok();
    }
    const int channels = clip_.skeleton.channel_count;
    std::vector<double>& values = clip_.motion.values;
    // Reserve no more than the remaining bytes can hold (a value and a separator take at least
    // two bytes), never what the header merely claims: the exact size when the lines with
    // something on them are as many as Frames: says, else at most 8 MB up front, beyond which
    // the vector grows geometrically as rows arrive.
    const std::size_t declared = static_cast<std::size_t>(frames) * channels;
    const std::size_t fit = lex_.remaining() / 2 + channels;
    constexpr std::size_t kMaxUpFront = std::size_t{1} << 20;  // values
    // Spilled, the values are written out every kSpillValues.
    constexpr std::size_t kSpillValues = std::size_t{1} << 17;
    if (spill_ != nullptr) {
      values.reserve(kSpillValues + static_cast<std::size_t>(channels));
    } else if (declared <= fit && declared > kMaxUpFront &&
               CountRows(lex_.cursor(), lex_.end(), true) == frames) {
      ReserveExactly(declared);
    } else {
      values.reserve(std::min({declared, fit, kMaxUpFront}));
    }
    Releaser releaser(mapped_, lex_.cursor());
    for (long long r = 0; r < frames; ++r) {
      releaser.Passed(lex_.cursor());
      const bool newline = lex_.SkipWhitespace();
      if (lex_.AtEnd()) {
        return Invalid(lex_.Here(), "Frames: says " + std::to_string(frames) +
                                        " but the data has " + std::to_string(r) + " rows");
      }
      if (!newline) return ExtraValuesOnLine(r - 1);
      for (int c = 0; c < channels; ++c) {
        if (c > 0) {
          lex_.SkipBlanks();
          if (lex_.AtLineEnd()) {
            return Invalid(lex_.Here(), "frame " + std::to_string(r) + " has " + std::to_string(c) +
                                            " values, expected " + std::to_string(channels));
          }
        }
        double v;
        const char* start = lex_.cursor();
        if (!lex_.ParseNumberAt(&v)) {
          return NumberError(
              BvhToken{lex_.PeekTokenText(), lex_.Here()},
              "a number (frame " + std::to_string(r) + ", channel " + std::to_string(c) + ")");
        }
        if (!IsAcceptedValue(v)) {
          const auto length = static_cast<std::size_t>(lex_.cursor() - start);
          const SourceLocation at{lex_.Here().line, lex_.Here().column - static_cast<int>(length)};
          return Invalid(at, "frame " + std::to_string(r) + ", channel " + std::to_string(c) +
                                 ": " + DescribeToken(std::string_view(start, length)) +
                                 " is outside " + AcceptedValueRange());
        }
        values.push_back(v);
      }
      if (spill_ != nullptr && (values.size() >= kSpillValues || r + 1 == frames)) {
        MOTIONDB_RETURN_IF_ERROR(spill_->Append(values));
        values.clear();
      }
    }
    releaser.Done(lex_.cursor());
    const bool newline = lex_.SkipWhitespace();
    if (lex_.AtEnd()) return Status::Ok();
    if (!newline) return ExtraValuesOnLine(frames - 1);
    // More rows than declared: count the non-empty lines left, for the message.
    const SourceLocation where = lex_.Here();
    long long rows = frames;
    while (!lex_.AtEnd()) {
      ++rows;
      while (!lex_.AtLineEnd()) {
        lex_.Next();  // the cursor is at a token, so this does not cross a line
        lex_.SkipBlanks();
      }
      lex_.SkipWhitespace();
    }
    return Invalid(where, "Frames: says " + std::to_string(frames) + " but the data has " +
                              std::to_string(rows) + " rows");
  }

  BvhLexer lex_;
  const BvhLimits& limits_;
  const Parallelism& parallel_;
  const MappedFile* mapped_;  // the input's mapping, or null
  MotionSpill* spill_;        // where the rows go, or null: into clip_.motion.values
  Clip clip_;
  std::vector<OpenBlock> stack_;
  std::unordered_map<std::string_view, SourceLocation> names_;
};

// Closes a FILE* on scope exit.
struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace

namespace {

Result<Clip> Read(std::string_view text, const BvhLimits& limits, const Parallelism& parallel,
                  const MappedFile* mapped, MotionSpill* spill) {
  if (text.size() > limits.max_bytes) {
    return Status(StatusCode::kResourceExhausted, SourceLocation{1, 1},
                  "input is " + std::to_string(text.size()) + " bytes, the limit is " +
                      std::to_string(limits.max_bytes));
  }
  // A UTF-8 byte order mark is not part of the text (some Windows exporters write one).
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  // Memory is the one limit the caps cannot promise; running out is reported, not thrown.
  try {
    Parser parser(text, limits, parallel, mapped, spill);
    return parser.Run();
  } catch (const std::bad_alloc&) {
    return ResourceExhausted("out of memory while reading BVH (" + std::to_string(text.size()) +
                             " bytes of input)");
  }
}

}  // namespace

Result<Clip> ReadBvh(std::string_view text, const BvhLimits& limits, const Parallelism& parallel) {
  return Read(text, limits, parallel, nullptr, nullptr);
}

Result<Clip> ReadBvh(const MappedFile& file, const BvhLimits& limits, const Parallelism& parallel,
                     MotionSpill* spill) {
  return Read(file.bytes(), limits, parallel, &file, spill);
}

Result<Clip> ReadBvhFile(const std::filesystem::path& path, const BvhLimits& limits,
                         const Parallelism& parallel) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) {
    if (ec == std::errc::no_such_file_or_directory) {
      return NotFound(path.string() + ": " + ec.message());
    }
    return InvalidArgument(path.string() + ": " + ec.message());
  }
  if (size > limits.max_bytes) {
    return ResourceExhausted(path.string() + ": file is " + std::to_string(size) +
                             " bytes, the limit is " + std::to_string(limits.max_bytes));
  }
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) return InvalidArgument(path.string() + ": " + std::strerror(errno));
  // Not zero-filled first: the read writes every byte (large_buffer.h).
  const auto bytes = static_cast<std::size_t>(size);
  std::unique_ptr<char[]> buffer;
  try {
    buffer.reset(new char[bytes == 0 ? 1 : bytes]);
  } catch (const std::bad_alloc&) {
    return ResourceExhausted(path.string() + ": out of memory reading " + std::to_string(bytes) +
                             " bytes");
  }
  AdviseHugePages(buffer.get(), bytes);
  const std::string_view text(buffer.get(), bytes);
  const std::size_t got = std::fread(buffer.get(), 1, bytes, f.get());
  if (got != bytes || std::ferror(f.get())) {
    return InvalidArgument(path.string() + ": read failed");
  }
  // The file may have grown since file_size(); such a file is rejected, not silently cut.
  if (std::fgetc(f.get()) != EOF) {
    return InvalidArgument(path.string() + ": file changed size while being read");
  }
  return ReadBvh(text, limits, parallel);
}

}  // namespace motiondb
