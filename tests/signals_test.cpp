// Signals while the program is blocked (issue 19): writing its output to a pipe nobody reads,
// inside and outside the render loop, and the handler itself removing temporaries while the
// process is blocked in a read.
#include "app/commands.h"
#include "app/interrupt.h"
#include "image/temporary_files.h"
#include "output_test_support.h"

#include <gtest/gtest.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::app;
using namespace hf::test;

namespace {
// A pipe whose reader never reads; the writer blocks once 64 KiB are in it.
struct StuckPipe {
  int fds[2] = {-1, -1};
  StuckPipe() { EXPECT_EQ(pipe2(fds, O_CLOEXEC), 0); }
  ~StuckPipe() {
    for (int fd : fds)
      if (fd >= 0) close(fd);
  }
  bool waitFull(pid_t child, double seconds) const {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    int previous = -1;
    while (std::chrono::steady_clock::now() < deadline) {
      int pending = 0;
      ioctl(fds[0], FIONREAD, &pending);
      if (pending >= 60000 && pending == previous) return true;  // full, and no longer growing
      previous = pending;
      if (waitpid(child, nullptr, WNOHANG) != 0) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
};
}  // namespace

// Blocked writing its output (a pipe nobody reads) outside the render loop: SIGTERM exits 130.
TEST(Signals, SigtermWhileBlockedOnOutputExits130) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kScene);
  StuckPipe stuck;
  // 100,000 missing frames, every second one: a list of about 600 KB.
  const pid_t child = start({.args = {"render", script.string(), "-o", (dir.path() / "f.####").string(), "--frames", "1-200000x2", "--list-missing"},
                             .stdoutFd = stuck.fds[1]});
  ASSERT_TRUE(stuck.waitFull(child, 20)) << "the child did not block on its output";
  kill(child, SIGTERM);
  EXPECT_EQ(finish(child, 5), kExitInterrupted);
}

// Blocked writing progress lines inside the render loop, where the first signal only asks for a
// graceful stop: the second one exits 130 at once, leaving only whole frames.
TEST(Signals, SecondSigtermExits130WhileTheRenderIsBlocked) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kScene);
  const fs::path out = dir.path() / "out";
  StuckPipe stuck;
  // Long paths make each progress line long, so the pipe fills after a few hundred frames.
  const std::string longName = out.string() + "/" + std::string(200, 'n') + ".####.png";
  const pid_t child = start({.args = {"render", script.string(), "-o", longName, "--frames", "1-100000", "--resolution", "8x6"},
                             .stderrFd = stuck.fds[1]});
  ASSERT_TRUE(stuck.waitFull(child, 30)) << "the child did not block on its progress";
  kill(child, SIGTERM);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  kill(child, SIGTERM);
  EXPECT_EQ(finish(child, 5), kExitInterrupted);
  expectOnlyWholeImages(out);
}

// The handler itself, in a forked child blocked in a read of a FIFO: a temporary being written is
// removed, nothing is renamed, and the exit status is 130.
TEST(Signals, HandlerRemovesTemporariesAndExits130WhileBlockedInARead) {
  TempDir dir;
  const fs::path fifo = dir.path() / "fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  const fs::path temporary = dir.path() / ".f.0001.exr.tmp-test";
  const std::string fifoName = fifo.string(), temporaryName = temporary.string();
  for (bool graceful : {false, true}) {
    int ready[2];
    ASSERT_EQ(pipe(ready), 0);
    const pid_t child = fork();
    if (child == 0) {
      installInterruptHandlers();
      std::optional<GracefulStop> stop;
      if (graceful) stop.emplace();
      hf::image::TemporaryFile registration(temporaryName.c_str());
      const int fd = open(temporaryName.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
      if (fd < 0 || write(fd, "partial", 7) != 7) _exit(101);
      const int in = open(fifoName.c_str(), O_RDWR);  // never at end of file: blocks for good
      char byte = 0;
      if (write(ready[1], "r", 1) != 1) _exit(102);
      for (;;) {
        const ssize_t got = read(in, &byte, 1);
        // Graceful: the first signal interrupts the read and is only a request; block again.
        if (got < 0 && errno == EINTR && interruptRequested()) continue;
        _exit(103);
      }
    }
    close(ready[1]);
    char byte = 0;
    ASSERT_EQ(read(ready[0], &byte, 1), 1);
    close(ready[0]);
    ASSERT_TRUE(fs::exists(temporary));
    kill(child, SIGTERM);
    if (graceful) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      EXPECT_EQ(waitpid(child, nullptr, WNOHANG), 0) << "the first signal in a graceful stop is a request";
      EXPECT_TRUE(fs::exists(temporary)) << "still being written";
      kill(child, SIGINT);
    }
    EXPECT_EQ(finish(child, 5), kExitInterrupted) << (graceful ? "graceful" : "immediate");
    EXPECT_FALSE(fs::exists(temporary)) << (graceful ? "graceful" : "immediate");
    EXPECT_FALSE(fs::exists(dir.path() / "f.0001.exr"));
  }
}
