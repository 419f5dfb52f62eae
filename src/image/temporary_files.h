// Temporary files being written, listed where a signal handler can find them: a process that
// must exit at once (SIGTERM while blocked, see app/interrupt.h) removes them first, so that no
// half-written temporary outlives it and nothing half-written is ever renamed into place.
#pragma once

namespace hf::image {

// Lists `path` for removeTemporaryFiles() from construction to destruction. Construct it BEFORE
// creating the file (removing a file that does not exist yet is harmless) and destroy it once the
// file has been renamed into place or removed. At most kMaxTemporaryFiles at once, paths of up to
// kMaxTemporaryPath - 1 bytes: beyond that the file is written unlisted (listed() says so) and an
// interrupted process may leave it behind, as a killed one may (a hidden name, never read).
class TemporaryFile {
 public:
  static constexpr int kMaxTemporaryFiles = 64;
  static constexpr int kMaxTemporaryPath = 4096;
  explicit TemporaryFile(const char* path) noexcept;
  ~TemporaryFile();
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  bool listed() const { return slot_ >= 0; }

 private:
  int slot_ = -1;
};

// Unlinks every listed temporary file. Async-signal-safe (atomics, memcpy and unlink only): for a
// signal handler about to _exit. A slot that changes while it is read is left alone.
void removeTemporaryFiles() noexcept;

}  // namespace hf::image
