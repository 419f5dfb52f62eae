// What the CLI's test programs (render_command_test, check_command_test, cli_test,
// pose_command_test, farm_test, ...) share: a scratch directory per test, a small scene, a render
// run in-process, and the real handfactory executable (HF_CLI_PATH) run as a child process.
#pragma once

#include "app/commands.h"
#include "temp_dir.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace hf::test {

// A ground and a ball under a camera keyed twice (1 s and 2 s), small and fast: 48x32 at 2 samples.
inline constexpr const char* kSmallScene =
    "RESOLUTION 48 32\n"
    "SAMPLES 2\n"
    "OBJECT ground PLANE 10\n"
    "OBJECT ball SPHERE 0.5 AT 0 0.5 0 COLOR 0.8 0.3 0.2\n"
    "CAMERA EYE 1 1 1 0 1.5 4\n"
    "CAMERA EYE 2 2 1 1 1.5 4\n";

// Every regular file under `dir` (recursively), relative to it and sorted; none when it does not exist.
inline std::vector<std::string> listFiles(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  if (!std::filesystem::exists(dir)) return names;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) names.push_back(std::filesystem::relative(entry.path(), dir).string());
  std::sort(names.begin(), names.end());
  return names;
}

// runRender in-process, with what it printed on stderr.
struct Captured {
  int status;
  std::string err;
};
inline Captured render(const app::RenderOptions& options) {
  ::testing::internal::CaptureStderr();
  const int status = app::runRender(options);
  return {status, ::testing::internal::GetCapturedStderr()};
}

// How runCli runs the program.
struct CliRun {
  pid_t* started = nullptr;                 // set: start it, store its pid here, return 0 at once
  std::filesystem::path outputFile;         // where stdout + stderr go (default: a temporary, removed)
  std::vector<std::string> environment;     // "NAME=value" set in the child; "NAME=" unsets NAME
};

// Runs the real CLI with stdout and stderr together in `output` (when given); its exit status, or
// 128 + the signal that killed it.
inline int runCli(const std::vector<std::string>& args, std::string* output = nullptr, const CliRun& how = {}) {
  const std::filesystem::path outPath =
      how.outputFile.empty() ? std::filesystem::temp_directory_path() / ("hf_cli_out_" + std::to_string(getpid())) : how.outputFile;
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(outPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDERR_FILENO);
    dup2(fd, STDOUT_FILENO);
    for (const std::string& entry : how.environment) {
      const std::size_t eq = entry.find('=');
      if (eq + 1 == entry.size()) unsetenv(entry.substr(0, eq).c_str());
      else setenv(entry.substr(0, eq).c_str(), entry.substr(eq + 1).c_str(), 1);
    }
    std::vector<char*> argv;
    std::string cli = HF_CLI_PATH;
    argv.push_back(cli.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(cli.c_str(), argv.data());
    _exit(127);
  }
  if (how.started) {
    *how.started = pid;
    return 0;
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (output) {
    std::ifstream in(outPath);
    *output = std::string(std::istreambuf_iterator<char>(in), {});
  }
  std::filesystem::remove(outPath);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace hf::test
