#include "engine/bvh_writer.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace motiondb {
namespace {

// Appends v with `digits` significant digits (general format), or the shortest text that reads
// back to exactly v when digits >= 17.
void AppendNumber(std::string* out, double v, int digits) {
  char buf[64];
  const auto r = digits >= 17
                     ? std::to_chars(buf, buf + sizeof buf, v)
                     : std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, digits);
  out->append(buf, r.ptr);
}

void Indent(std::string* out, int depth) { out->append(static_cast<std::size_t>(depth), '\t'); }

void AppendVec(std::string* out, const Vec3& v, int digits) {
  for (int k = 0; k < 3; ++k) {
    out->push_back(' ');
    AppendNumber(out, v[k], digits);
  }
}

}  // namespace

std::string WriteBvh(const Clip& clip, const BvhWriteOptions& options) {
  const int digits = std::clamp(options.significant_digits, 6, 17);
  const Skeleton& sk = clip.skeleton;
  const int n = static_cast<int>(sk.joints.size());
  std::vector<std::vector<int>> children(static_cast<std::size_t>(n));
  std::vector<int> roots;
  for (int i = 0; i < n; ++i) {
    const int p = sk.joints[i].parent;
    if (p >= 0 && p < n) {
      children[p].push_back(i);
    } else {
      roots.push_back(i);
    }
  }

  std::string out = "HIERARCHY\n";
  // Joints in the order written; the data columns follow this order.
  std::vector<int> order;
  order.reserve(static_cast<std::size_t>(n));
  // An explicit stack instead of recursion: a deep chain must not overflow the call stack.
  struct Entry {
    int joint;
    int indent;
    bool opened = false;         // its header (name, OFFSET, CHANNELS) is written
    std::size_t next_child = 0;  // children written so far
  };
  std::vector<Entry> stack;
  for (int root : roots) {
    stack.push_back({root, 0});
    while (!stack.empty()) {
      Entry& e = stack.back();
      const Joint& j = sk.joints[e.joint];
      const int indent = e.indent;
      if (!e.opened) {
        e.opened = true;
        Indent(&out, indent);
        out += j.parent < 0 ? "ROOT " : "JOINT ";
        out += j.name;
        out += '\n';
        Indent(&out, indent);
        out += "{\n";
        Indent(&out, indent + 1);
        out += "OFFSET";
        AppendVec(&out, j.offset, digits);
        out += '\n';
        if (!j.channels.empty()) {
          Indent(&out, indent + 1);
          out += "CHANNELS ";
          out += std::to_string(j.channels.size());
          for (ChannelType c : j.channels) {
            out += ' ';
            out += ChannelName(c);
          }
          out += '\n';
        }
        order.push_back(e.joint);
      }
      const auto& kids = children[e.joint];
      if (e.next_child < kids.size()) {
        const int child = kids[e.next_child++];
        stack.push_back({child, indent + 1});  // invalidates e
        continue;
      }
      // All child joints written: End Sites come after them, then the closing brace.
      for (const Vec3& site : j.end_sites) {
        Indent(&out, indent + 1);
        out += "End Site\n";
        Indent(&out, indent + 1);
        out += "{\n";
        Indent(&out, indent + 2);
        out += "OFFSET";
        AppendVec(&out, site, digits);
        out += '\n';
        Indent(&out, indent + 1);
        out += "}\n";
      }
      Indent(&out, indent);
      out += "}\n";
      stack.pop_back();
    }
  }

  const Motion& m = clip.motion;
  // A value takes at most digits + 7 bytes ("-d.ddde-308" plus a separator).
  out.reserve(out.size() + 64 + m.values.size() * static_cast<std::size_t>(digits + 7));
  out += "MOTION\nFrames: ";
  out += std::to_string(m.frames);
  out += "\nFrame Time: ";
  AppendNumber(&out, m.frame_time, 17);  // exact: the frame rate must not drift
  out += '\n';
  for (int f = 0; f < m.frames; ++f) {
    const auto row = m.frame(f);
    bool first = true;
    for (int joint : order) {
      const Joint& j = sk.joints[joint];
      for (std::size_t k = 0; k < j.channels.size(); ++k) {
        if (!first) out += ' ';
        first = false;
        AppendNumber(&out, row[static_cast<std::size_t>(j.first_channel) + k], digits);
      }
    }
    out += '\n';
  }
  return out;
}

namespace {
struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
}  // namespace

Status WriteBvhFile(const Clip& clip, const std::filesystem::path& path,
                    const BvhWriteOptions& options) {
  const std::string text = WriteBvh(clip, options);
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "wb"));
  if (!f) return InvalidArgument(path.string() + ": cannot open for writing");
  if (std::fwrite(text.data(), 1, text.size(), f.get()) != text.size()) {
    return Unavailable(path.string() + ": write failed (disk full?)");
  }
  // fclose flushes; its failure is a lost write too.
  if (std::fclose(f.release()) != 0) return Unavailable(path.string() + ": write failed on close");
  return Status::Ok();
}

}  // namespace motiondb
