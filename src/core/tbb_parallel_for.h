// The ParallelFor of core/parallel_for.h on TBB (its chunks are tbb::blocked_range's), for the
// callers of the jobs: link hf_parallel to use it. It runs in the caller's task arena, so
// tbb::task_arena and tbb::global_control limit its threads.
#pragma once

#include "core/parallel_for.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace hf {

inline void tbbParallelFor(std::size_t begin, std::size_t end, std::size_t grain, ChunkBody body) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, grain),
                    [&](const tbb::blocked_range<std::size_t>& range) { body(range.begin(), range.end()); });
}

}  // namespace hf
