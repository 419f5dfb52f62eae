#include "image/temporary_files.h"

#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstring>

namespace hf::image {

namespace {

// One listed file. `state` packs a generation (bits 2 and up, bumped on every listing) with
// kFree, kBusy (being filled in or cleared: not to be read) or kListed, so that a reader can tell
// whether the path it copied was changed under it (a seqlock).
constexpr std::uint64_t kFree = 0, kBusy = 1, kListed = 2, kStateMask = 3;

struct Slot {
  std::atomic<std::uint64_t> state{kFree};
  char path[TemporaryFile::kMaxTemporaryPath] = {};
};
static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "the signal handler needs lock-free atomics");

Slot gSlots[TemporaryFile::kMaxTemporaryFiles];

}  // namespace

TemporaryFile::TemporaryFile(const char* path) noexcept {
  const std::size_t length = std::strlen(path);
  if (length >= static_cast<std::size_t>(kMaxTemporaryPath)) return;
  for (int i = 0; i < kMaxTemporaryFiles; ++i) {
    std::uint64_t state = gSlots[i].state.load(std::memory_order_relaxed);
    if ((state & kStateMask) != kFree) continue;
    const std::uint64_t generation = (state >> 2) + 1;
    if (!gSlots[i].state.compare_exchange_strong(state, generation << 2 | kBusy, std::memory_order_acquire)) continue;
    std::memcpy(gSlots[i].path, path, length + 1);
    gSlots[i].state.store(generation << 2 | kListed, std::memory_order_release);
    slot_ = i;
    return;
  }
}

TemporaryFile::~TemporaryFile() {
  if (slot_ < 0) return;
  const std::uint64_t generation = gSlots[slot_].state.load(std::memory_order_relaxed) >> 2;
  gSlots[slot_].state.store(generation << 2 | kBusy, std::memory_order_release);
  gSlots[slot_].state.store(generation << 2 | kFree, std::memory_order_release);
}

void removeTemporaryFiles() noexcept {
  char path[TemporaryFile::kMaxTemporaryPath];
  for (Slot& slot : gSlots) {
    const std::uint64_t before = slot.state.load(std::memory_order_acquire);
    if ((before & kStateMask) != kListed) continue;
    std::memcpy(path, slot.path, sizeof path);
    path[sizeof path - 1] = '\0';
    std::atomic_thread_fence(std::memory_order_acquire);
    if (slot.state.load(std::memory_order_relaxed) != before) continue;  // changed while copied
    ::unlink(path);
  }
}

}  // namespace hf::image
