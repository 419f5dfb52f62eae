#include "app/interrupt.h"

#include "app/commands.h"
#include "image/temporary_files.h"

#include <unistd.h>

#include <csignal>
#include <cstring>

namespace hf::app {

namespace {

std::atomic<bool> gInterrupted{false};
std::atomic<bool> gGraceful{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs lock-free atomics");

void say(const char* text) {
  const ssize_t ignored = ::write(STDERR_FILENO, text, std::strlen(text));
  (void)ignored;
}

// Async-signal-safe only: the temporaries' unlink(2), write(2) and _exit(2).
[[noreturn]] void exitNow() {
  image::removeTemporaryFiles();
  say("\nhandfactory: interrupted: stopped at once; files being written were removed, finished frames stay (rerun with --skip-existing)\n");
  ::_exit(kExitInterrupted);
}

extern "C" void onInterrupt(int) {
  const bool again = gInterrupted.exchange(true);
  if (again || !gGraceful.load()) exitNow();
  ::alarm(kInterruptGraceSeconds);  // the loop that polls the flag has this long to stop
}

extern "C" void onGraceOver(int) {
  if (gInterrupted.load()) exitNow();
}

void handle(int signal, void (*handler)(int), bool keepIgnored) {
  struct sigaction action {};
  if (keepIgnored && ::sigaction(signal, nullptr, &action) == 0 && action.sa_handler == SIG_IGN) return;
  action = {};
  action.sa_handler = handler;
  sigemptyset(&action.sa_mask);
  // No SA_RESTART: a blocking read or write in the thread that takes the signal returns EINTR.
  ::sigaction(signal, &action, nullptr);
}

}  // namespace

void installInterruptHandlers() {
  handle(SIGINT, onInterrupt, true);
  handle(SIGTERM, onInterrupt, false);
  handle(SIGALRM, onGraceOver, false);
}

bool interruptRequested() { return gInterrupted.load(); }

const std::atomic<bool>* interruptFlag() { return &gInterrupted; }

GracefulStop::GracefulStop() { gGraceful.store(true); }

GracefulStop::~GracefulStop() {
  gGraceful.store(false);
  // A request that came during the loop is being answered (the caller reports and returns 130);
  // a signal from now on ends the process at once.
}

}  // namespace hf::app
