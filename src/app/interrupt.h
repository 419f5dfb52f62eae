// SIGINT and SIGTERM: exit 130 (docs/cli.md) wherever the program is, even blocked in a read or a
// write that never returns, and never leave a half-written file behind.
//
// Outside a GracefulStop (loading a script and its assets, --list-missing, check, diff, ...) a
// signal removes the temporary files being written (image/temporary_files.h) and ends the process
// at once with _exit(130). Inside one (the render loop, which polls interruptRequested() between
// frames and inside the tracer) the first signal only asks for a stop: the frame being rendered
// is dropped, the one being written is finished; a second signal, or kInterruptGraceSeconds
// without the loop having stopped (a write blocked on a hung file system, say), ends it at once
// as above. Either way a final file is whole or absent: only a complete, checked temporary is ever
// renamed into place, and the rename is atomic.
#pragma once

#include <atomic>

namespace hf::app {

inline constexpr unsigned kInterruptGraceSeconds = 10;

// Installs the handlers for SIGINT and SIGTERM (a SIGINT ignored by the parent, as for a
// background job of a non-interactive shell, stays ignored). main() calls it first thing.
void installInterruptHandlers();

// The stop request; also what the tracer polls (render::renderFrameInto's `cancel`).
bool interruptRequested();
const std::atomic<bool>* interruptFlag();

// While one exists, the first signal is a request (see above). Not nested.
class GracefulStop {
 public:
  GracefulStop();
  ~GracefulStop();
  GracefulStop(const GracefulStop&) = delete;
  GracefulStop& operator=(const GracefulStop&) = delete;
};

}  // namespace hf::app
