// What the output-safety tests (output_files_test, signals_test, cli_checks_test) share: a small
// scene, the CLI run as a child under limits (Child, start, finish, run: a file size limit, a mount
// namespace, a working directory, its own stdout and stderr), and the check that a folder holds
// only whole images.
#pragma once

#include "image/file_check.h"
#include "image/image_io.h"
#include "temp_dir.h"

#include <gtest/gtest.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace hf::test {

namespace fs = std::filesystem;
using hf::image::Format;

// Frames 1 to 40 with no warning: two camera keys.
inline constexpr const char* kScene =
    "RESOLUTION 64 48\n"
    "SAMPLES 1\n"
    "OBJECT ground PLANE 10\n"
    "OBJECT ball SPHERE 0.5 AT 0 0.5 0 COLOR 0.8 0.3 0.2\n"
    "CAMERA EYE 1 1 1 0 1.5 4\n"
    "CAMERA EYE 40 40 1 1 1.5 4\n";

inline std::string readText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

inline void writeText(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// How a child runs the CLI.
struct Child {
  std::vector<std::string> args;
  std::optional<rlim_t> fileSizeLimit;  // RLIMIT_FSIZE, with SIGXFSZ ignored so writes fail with EFBIG
  int mountNamespace = -1;              // setns() into it first
  fs::path workingDirectory;            // chdir first (empty: stay)
  int stdoutFd = -1, stderrFd = -1;     // dup2'ed when >= 0 (else to `log`)
  fs::path log;                         // stdout + stderr (default: discarded)
};

// The program under test: this build's, or HF_TEST_CLI's (to run these tests against another
// build, e.g. one from before a fix).
inline std::string cliPath() {
  const char* other = std::getenv("HF_TEST_CLI");
  return other && *other ? other : HF_CLI_PATH;
}

// Starts the CLI as a child; only async-signal-safe calls between fork and exec (the test
// process may have threads).
inline pid_t start(const Child& how) {
  std::vector<std::string> words = {cliPath()};
  words.insert(words.end(), how.args.begin(), how.args.end());
  std::vector<char*> argv;
  for (std::string& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);
  const std::string log = how.log.empty() ? std::string("/dev/null") : how.log.string();
  const std::string cwd = how.workingDirectory.string();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  if (how.mountNamespace >= 0 && setns(how.mountNamespace, CLONE_NEWNS) != 0) _exit(120);
  if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(121);
  const int logFd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  dup2(how.stdoutFd >= 0 ? how.stdoutFd : logFd, STDOUT_FILENO);
  dup2(how.stderrFd >= 0 ? how.stderrFd : logFd, STDERR_FILENO);
  if (how.fileSizeLimit) {
    signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{*how.fileSizeLimit, *how.fileSizeLimit};
    if (setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(122);
  }
  execv(argv[0], argv.data());
  _exit(127);
}

// The exit status (128 + signal when killed); -1 when it had not ended after `seconds` (it is
// killed then).
inline int finish(pid_t pid, double seconds = 30) {
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

inline int run(Child how, std::string* output = nullptr, double seconds = 30) {
  const fs::path log = fs::temp_directory_path() / ("hf_output_safety_" + std::to_string(getpid()) + ".log");
  if (how.log.empty()) how.log = log;
  const int status = finish(start(how), seconds);
  if (output) *output = readText(how.log);
  fs::remove(log);
  return status;
}

// Every file in `dir` (not recursive) with its size.
inline std::map<std::string, std::uintmax_t> filesIn(const fs::path& dir) {
  std::map<std::string, std::uintmax_t> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file()) files[entry.path().filename().string()] = entry.file_size();
  return files;
}

inline std::optional<Format> imageFormat(const std::string& name) {
  if (name.size() > 4 && name.compare(name.size() - 4, 4, ".exr") == 0) return Format::Exr;
  if (name.size() > 4 && name.compare(name.size() - 4, 4, ".png") == 0) return Format::Png;
  return std::nullopt;
}

// No hidden temporary is left, and every image in `dir` is whole (and reads back).
inline void expectOnlyWholeImages(const fs::path& dir) {
  for (const auto& [name, bytes] : filesIn(dir)) {
    EXPECT_NE(name.front(), '.') << "a temporary stayed behind: " << name;
    if (std::optional<Format> format = imageFormat(name)) {
      std::string problem;
      EXPECT_TRUE(hf::image::isWholeImageFile(dir / name, *format, &problem)) << name << " (" << bytes << " bytes): " << problem;
      EXPECT_NO_THROW(hf::image::readFrame(dir / name)) << name;
    }
  }
}

}  // namespace hf::test
