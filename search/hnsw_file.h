// Reads a graph written by hnswlib's saveIndex (the .hnsw file of a candidate index,
// ann_index.h) into a HierarchicalNSW, as hnswlib's own loadIndex does, but with a few large
// reads. hnswlib 0.6.2's loadIndex checks the file by seeking past every node's link list with
// two tellg calls each (a system call apiece: 2-3 million at a million clips, most of a
// restart's load time on a virtual machine) and first-touches its 300 MB level-0 block page by
// page. Here the link lists are read in one piece and checked in memory, and the level-0 block
// is backed by huge pages (engine/large_buffer.h). The file format is hnswlib's, unchanged.
// Header-only: hnswlib 0.6.2 defines functions in its headers, so only search/ann_index.cc
// includes it (search/hnswlib_include.h).
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "engine/large_buffer.h"
#include "engine/status.h"
#include "search/batch_reader.h"
#include "search/hnswlib_include.h"
#include "storage/unique_fd.h"

namespace motiondb::search {

namespace hnsw_file_detail {

using Graph = hnswlib::HierarchicalNSW<float>;

// One field of saveIndex's header, in its member's own type (hnswlib writes each as raw bytes).
template <typename T>
bool Take(std::string_view& in, T& field) {
  if (in.size() < sizeof(T)) return false;
  std::memcpy(&field, in.data(), sizeof(T));
  in.remove_prefix(sizeof(T));
  return true;
}

}  // namespace hnsw_file_detail

// Room for at least `min_capacity` nodes (hnswlib's max_elements) before the graph must grow.
// kInvalidArgument, naming the file, when it is missing, truncated or not a graph of `space`'s
// dimensions (the caller builds the index anew); kResourceExhausted when memory runs out.
inline Result<std::unique_ptr<hnswlib::HierarchicalNSW<float>>> LoadHnswGraph(
    const std::string& path, hnswlib::SpaceInterface<float>* space, std::size_t min_capacity = 0) {
  using namespace hnsw_file_detail;
  auto bad = [&](const std::string& what) { return InvalidArgument(path + ": " + what); };
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) return bad(std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return bad(std::string("cannot stat: ") + std::strerror(errno));
  const auto file_size = static_cast<std::uint64_t>(st.st_size);

  // A graph the destructor can free whatever step fails: nothing allocated yet.
  auto g = std::make_unique<Graph>(space);
  g->data_level0_memory_ = nullptr;
  g->linkLists_ = nullptr;
  g->visited_list_pool_ = nullptr;
  g->cur_element_count = 0;
  g->num_deleted_ = 0;

  // The header, field by field in saveIndex's order.
  char head[256];
  const std::size_t head_read =
      static_cast<std::size_t>(std::min<std::uint64_t>(sizeof head, file_size));
  if (!PreadAll(fd.get(), head, head_read, 0)) return bad("cannot read the header");
  std::string_view in(head, head_read);
  std::size_t count = 0;
  if (!Take(in, g->offsetLevel0_) || !Take(in, g->max_elements_) || !Take(in, count) ||
      !Take(in, g->size_data_per_element_) || !Take(in, g->label_offset_) ||
      !Take(in, g->offsetData_) || !Take(in, g->maxlevel_) || !Take(in, g->enterpoint_node_) ||
      !Take(in, g->maxM_) || !Take(in, g->maxM0_) || !Take(in, g->M_) || !Take(in, g->mult_) ||
      !Take(in, g->ef_construction_)) {
    return bad("truncated header");
  }
  const std::uint64_t level0_at = head_read - in.size();
  g->data_size_ = space->get_data_size();
  g->fstdistfunc_ = space->get_dist_func();
  g->dist_func_param_ = space->get_dist_func_param();
  g->size_links_level0_ = g->maxM0_ * sizeof(hnswlib::tableint) + sizeof(hnswlib::linklistsizeint);
  g->size_links_per_element_ =
      g->maxM_ * sizeof(hnswlib::tableint) + sizeof(hnswlib::linklistsizeint);
  if (g->M_ < 1 || g->M_ > 10000 || g->maxM0_ < g->maxM_ || g->offsetLevel0_ != 0 ||
      g->offsetData_ != g->size_links_level0_ ||
      g->label_offset_ != g->size_links_level0_ + g->data_size_ ||
      g->size_data_per_element_ != g->label_offset_ + sizeof(hnswlib::labeltype)) {
    return bad("not a graph of " + std::to_string(g->data_size_ / sizeof(float)) +
               "-value vectors");
  }
  if (count > g->max_elements_ || g->max_elements_ > (std::uint64_t{1} << 32) ||
      level0_at + std::uint64_t{count} * g->size_data_per_element_ > file_size) {
    return bad("truncated level 0");
  }
  if (count > 0 && (g->enterpoint_node_ >= count || g->maxlevel_ < 0)) {
    return bad("damaged entry point");
  }
  g->max_elements_ = std::max<std::size_t>(g->max_elements_, min_capacity);
  const std::size_t capacity = g->max_elements_;

  // Level 0: one block of `capacity` nodes, the first `count` read in one piece.
  g->data_level0_memory_ = static_cast<char*>(std::malloc(capacity * g->size_data_per_element_));
  if (g->data_level0_memory_ == nullptr) return ResourceExhausted(path + ": out of memory");
  AdviseHugePages(g->data_level0_memory_, capacity * g->size_data_per_element_);
  const std::size_t level0_bytes = count * g->size_data_per_element_;
  if (!PreadAll(fd.get(), g->data_level0_memory_, level0_bytes, static_cast<off_t>(level0_at))) {
    return bad("cannot read level 0");
  }

  // The upper levels: per node a 4-byte size, then its link lists; checked as hnswlib does (they
  // end exactly at the end of the file), in memory.
  const std::uint64_t rest_at = level0_at + level0_bytes;
  std::string rest(static_cast<std::size_t>(file_size - rest_at), '\0');
  if (!PreadAll(fd.get(), rest.data(), rest.size(), static_cast<off_t>(rest_at))) {
    return bad("cannot read the upper levels");
  }
  g->linkLists_ = static_cast<char**>(std::malloc(sizeof(void*) * capacity));
  if (g->linkLists_ == nullptr) return ResourceExhausted(path + ": out of memory");
  g->element_levels_ = std::vector<int>(capacity);  // 0: no upper-level list to free
  g->cur_element_count = count;
  std::string_view links = rest;
  for (std::size_t i = 0; i < count; ++i) {
    unsigned int size = 0;
    if (!Take(links, size)) return bad("truncated upper levels");
    g->linkLists_[i] = nullptr;
    if (size == 0) continue;
    if (size % g->size_links_per_element_ != 0 || links.size() < size) {
      return bad("damaged upper levels");
    }
    g->linkLists_[i] = static_cast<char*>(std::malloc(size));
    if (g->linkLists_[i] == nullptr) return ResourceExhausted(path + ": out of memory");
    std::memcpy(g->linkLists_[i], links.data(), size);
    links.remove_prefix(size);
    g->element_levels_[i] = static_cast<int>(size / g->size_links_per_element_);
  }
  if (!links.empty()) return bad("bytes after the upper levels");

  std::vector<std::mutex>(capacity).swap(g->link_list_locks_);
  std::vector<std::mutex>(Graph::max_update_element_locks).swap(g->link_list_update_locks_);
  g->visited_list_pool_ = new hnswlib::VisitedListPool(1, static_cast<int>(capacity));
  g->revSize_ = 1.0 / g->mult_;
  g->setEf(10);
  g->label_lookup_.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    g->label_lookup_[g->getExternalLabel(static_cast<hnswlib::tableint>(i))] =
        static_cast<hnswlib::tableint>(i);
    if (g->isMarkedDeleted(static_cast<hnswlib::tableint>(i))) ++g->num_deleted_;
  }
  return g;
}

}  // namespace motiondb::search
