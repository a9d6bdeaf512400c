// hnswlib, as the search library includes it. hnswlib 0.6.2 defines functions in its headers
// without `inline`, so one source file of a binary includes it: search/ann_index.cc (with
// search/hnsw_file.h).
//
// hnswlib's SSE path prefetches the entry after the last link of a list (hnswalg.h
// searchBaseLayer: *(datal + j + 1)), a 4-byte read past a malloc'ed link list. It is only a
// prefetch address and stays inside malloc's 16-byte granule, but AddressSanitizer reports it;
// sanitizer builds use hnswlib's plain loops instead.
#pragma once

#if defined(__SANITIZE_ADDRESS__)
#define NO_MANUAL_VECTORIZATION
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NO_MANUAL_VECTORIZATION
#endif
#endif
#include <hnswlib/hnswlib.h>
