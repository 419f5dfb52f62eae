// How a job's loops run in parallel: the caller decides, as with ozz-animation's jobs. A job that has
// a loop worth spreading over threads takes a ParallelFor (core/tbb_parallel_for.h has TBB's); none
// starts threads or allocates by itself. Every chunk of a job's loop writes its own outputs, so the
// result never depends on the chunking or on the thread count.
#pragma once

#include <cstddef>
#include <type_traits>

namespace hf {

// A non-owning reference to a loop body, body(begin, end) over one chunk (no allocation, unlike
// std::function); valid while the callable it refers to lives.
class ChunkBody {
 public:
  template <class F>
    requires(!std::is_same_v<std::remove_cvref_t<F>, ChunkBody>)
  ChunkBody(const F& body)  // implicit: a lambda passes as a body
      : body_(&body), call_([](const void* b, std::size_t begin, std::size_t end) { (*static_cast<const F*>(b))(begin, end); }) {}
  void operator()(std::size_t begin, std::size_t end) const { call_(body_, begin, end); }

 private:
  const void* body_;
  void (*call_)(const void*, std::size_t, std::size_t);
};

// Calls body on chunks that partition [begin, end), each about `grain` long, on any threads and in
// any order, and returns when all are done. Never called with an empty range.
using ParallelFor = void (*)(std::size_t begin, std::size_t end, std::size_t grain, ChunkBody body);

// body over [begin, end): with parallelFor, or (null) on the calling thread in one chunk.
inline void forChunks(ParallelFor parallelFor, std::size_t begin, std::size_t end, std::size_t grain, ChunkBody body) {
  if (begin >= end) return;
  if (parallelFor) parallelFor(begin, end, grain, body);
  else body(begin, end);
}

}  // namespace hf
