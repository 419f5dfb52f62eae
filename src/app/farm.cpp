#include "app/farm.h"

#include "app/commands.h"
#include "script/resolve.h"

#include <fcntl.h>
#include <nlohmann/json.hpp>
#include <openssl/evp.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <system_error>

extern char** environ;

namespace hf::app {

namespace fs = std::filesystem;

namespace {

// A whole decimal number in [0, limit], digits only ("+3", " 3", "3x" are not).
std::optional<long long> parseCount(std::string_view text, long long limit) {
  if (text.empty()) return std::nullopt;
  for (char c : text)
    if (c < '0' || c > '9') return std::nullopt;
  long long value = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value > limit) return std::nullopt;
  return value;
}

constexpr long long kMaxChunks = 1'000'000;

std::string isoTimeUtc(std::chrono::system_clock::time_point when) {
  const std::time_t seconds = std::chrono::system_clock::to_time_t(when);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buffer;
}

std::string errnoText(int error) { return std::error_code(error, std::generic_category()).message(); }

// Runs `argv` (looked up on PATH) with the environment plus `extraEnvironment` ("NAME=value",
// replacing NAME) and waits: its exit status, 128 + signal when killed, or -errno when it could
// not be started.
int runProgram(const std::vector<std::string>& argv, const std::vector<std::string>& extraEnvironment) {
  std::vector<std::string> environment;
  for (char** entry = environ; *entry; ++entry) {
    const std::string text = *entry;
    bool replaced = false;
    for (const std::string& extra : extraEnvironment)
      replaced = replaced || text.compare(0, extra.find('=') + 1, extra, 0, extra.find('=') + 1) == 0;
    if (!replaced) environment.push_back(text);
  }
  environment.insert(environment.end(), extraEnvironment.begin(), extraEnvironment.end());
  std::vector<char*> args, envp;
  for (const std::string& word : argv) args.push_back(const_cast<char*>(word.c_str()));
  args.push_back(nullptr);
  for (const std::string& entry : environment) envp.push_back(const_cast<char*>(entry.c_str()));
  envp.push_back(nullptr);
  pid_t child = 0;
  const int spawnError = ::posix_spawnp(&child, args[0], nullptr, nullptr, args.data(), envp.data());
  if (spawnError != 0) return -spawnError;
  int status = 0;
  while (::waitpid(child, &status, 0) < 0)
    if (errno != EINTR) return -errno;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

}  // namespace

std::optional<Chunk> parseChunk(std::string_view text, std::string* error) {
  const std::size_t slash = text.find('/');
  const auto index = slash == std::string_view::npos ? std::nullopt : parseCount(text.substr(0, slash), kMaxChunks);
  const auto count = slash == std::string_view::npos ? std::nullopt : parseCount(text.substr(slash + 1), kMaxChunks);
  if (!index || !count || *count < 1 || *index < 1 || *index > *count) {
    *error = "--chunk must be i/n with 1 <= i <= n <= " + std::to_string(kMaxChunks) + " (e.g. 3/8: the third of eight slices), got '" +
             std::string(text) + "'";
    return std::nullopt;
  }
  return Chunk{static_cast<int>(*index), static_cast<int>(*count)};
}

std::vector<int> framesOfChunk(const std::vector<int>& frames, Chunk chunk) {
  const long long total = static_cast<long long>(frames.size());
  const auto begin = static_cast<std::size_t>((chunk.index - 1) * total / chunk.count);
  const auto end = static_cast<std::size_t>(chunk.index * total / chunk.count);
  return std::vector<int>(frames.begin() + static_cast<std::ptrdiff_t>(begin), frames.begin() + static_cast<std::ptrdiff_t>(end));
}

Environment processEnvironment() {
  return [](const char* name) -> const char* { return std::getenv(name); };
}

std::optional<Chunk> chunkFromSlurm(const Environment& environment, std::string* error) {
  const char* idText = environment("SLURM_ARRAY_TASK_ID");
  if (!idText) return std::nullopt;
  auto read = [&](const char* name, std::optional<long long> fallback) -> std::optional<long long> {
    const char* text = environment(name);
    if (!text) return fallback;
    std::optional<long long> value = parseCount(text, 1'000'000'000LL);
    if (!value) *error = std::string(name) + " is '" + text + "', not a whole number; pass --chunk i/n";
    return value;
  };
  const std::optional<long long> id = read("SLURM_ARRAY_TASK_ID", std::nullopt);
  if (!id) return std::nullopt;
  const std::optional<long long> minimum = read("SLURM_ARRAY_TASK_MIN", 1);
  const std::optional<long long> step = read("SLURM_ARRAY_TASK_STEP", 1);
  const std::optional<long long> maximum = read("SLURM_ARRAY_TASK_MAX", -1);
  const std::optional<long long> countGiven = read("SLURM_ARRAY_TASK_COUNT", -1);
  if (!minimum || !step || !maximum || !countGiven) return std::nullopt;
  const std::string where = " (SLURM_ARRAY_TASK_ID " + std::to_string(*id) + ", MIN " + std::to_string(*minimum) + ", STEP " +
                            std::to_string(*step) + (*maximum >= 0 ? ", MAX " + std::to_string(*maximum) : std::string()) +
                            (*countGiven >= 0 ? ", COUNT " + std::to_string(*countGiven) : std::string()) + "); pass --chunk i/n";
  if (*step < 1) {
    *error = "a Slurm array step below 1" + where;
    return std::nullopt;
  }
  long long count = *countGiven;
  if (*maximum >= 0) {
    if (*maximum < *minimum || (*maximum - *minimum) % *step != 0) {
      *error = "the Slurm array is not a regular range" + where;
      return std::nullopt;
    }
    const long long fromRange = (*maximum - *minimum) / *step + 1;
    if (count >= 0 && count != fromRange) {
      *error = "the Slurm array's task IDs are not evenly spaced (a list such as --array=1,4,9?)" + where;
      return std::nullopt;
    }
    count = fromRange;
  }
  if (count < 1) {
    *error = "Slurm gives neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX" + where;
    return std::nullopt;
  }
  if (*id < *minimum || (*id - *minimum) % *step != 0 || (*id - *minimum) / *step >= count || count > kMaxChunks) {
    *error = "the Slurm array task is outside its array" + where;
    return std::nullopt;
  }
  return Chunk{static_cast<int>((*id - *minimum) / *step + 1), static_cast<int>(count)};
}

FileDigest digestFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read \"" + path + "\" to hash it");
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> context(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  if (!context || EVP_DigestInit_ex(context.get(), EVP_sha256(), nullptr) != 1) throw std::runtime_error("OpenSSL cannot start a SHA-256");
  FileDigest digest;
  digest.path = path;
  std::vector<char> block(1 << 20);
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    const std::streamsize got = in.gcount();
    if (got > 0) {
      EVP_DigestUpdate(context.get(), block.data(), static_cast<std::size_t>(got));
      digest.bytes += static_cast<std::uint64_t>(got);
    }
  }
  if (in.bad()) throw std::runtime_error("cannot read \"" + path + "\" to hash it");
  unsigned char value[EVP_MAX_MD_SIZE];
  unsigned length = 0;
  EVP_DigestFinal_ex(context.get(), value, &length);
  static const char* const kHex = "0123456789abcdef";
  for (unsigned i = 0; i < length; ++i) {
    digest.sha256 += kHex[value[i] >> 4];
    digest.sha256 += kHex[value[i] & 15];
  }
  return digest;
}

RecordLog::RecordLog(const std::string& path, const Environment& environment, std::optional<Chunk> chunk) : path_(path) {
  if (const fs::path parent = fs::path(path).parent_path(); !parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw std::runtime_error("cannot create the directory of the record \"" + path + "\": " + ec.message());
  }
  // O_NONBLOCK: a FIFO at that name must not block the open (it is refused just below).
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC | O_NOCTTY | O_NONBLOCK, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot open the record \"" + path + "\" for appending: " + errnoText(errno));
  struct stat info {};
  if (::fstat(fd_, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("the record \"" + path + "\" is not a regular file (lines are appended under a lock, and cut back when a write fails)");
  }
  ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) & ~O_NONBLOCK);
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "unknown");
  host_ = host;
  auto value = [&](const char* name) {
    const char* text = environment(name);
    return text ? std::string(text) : std::string();
  };
  job_ = value("SLURM_ARRAY_JOB_ID");
  if (job_.empty()) job_ = value("SLURM_JOB_ID");
  task_ = value("SLURM_ARRAY_TASK_ID");
  if (chunk) chunk_ = std::to_string(chunk->index) + "/" + std::to_string(chunk->count);
}

RecordLog::~RecordLog() {
  if (fd_ >= 0) ::close(fd_);
}

std::string RecordLog::line(const FrameRecord& record) const {
  nlohmann::ordered_json files = nlohmann::ordered_json::array();
  for (const FileDigest& file : record.files)
    files.push_back({{"path", file.path}, {"bytes", file.bytes}, {"sha256", file.sha256}});
  nlohmann::ordered_json json = {
      {"frame", record.frame},
      {"status", record.status},
      {"files", files},
      {"seconds", std::round(record.seconds * 1000.0) / 1000.0},
      {"finished", isoTimeUtc(std::chrono::system_clock::now())},
      {"host", host_},
      {"job", job_},
      {"task", task_},
      {"chunk", chunk_},
      {"error", record.error},
  };
  // Invalid UTF-8 in a path or message is replaced rather than thrown on.
  return json.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

void RecordLog::append(const FrameRecord& record) {
  const std::string text = line(record) + "\n";
  struct flock lock {};
  lock.l_type = F_WRLCK;
  lock.l_whence = SEEK_SET;  // start 0, length 0: the whole file, however long it grows
  while (::fcntl(fd_, F_SETLKW, &lock) != 0)
    if (errno != EINTR) throw std::runtime_error("cannot lock the record \"" + path_ + "\": " + errnoText(errno));
  // Where this line starts: a write that fails part-way (a full disk) is cut back to here, so the
  // file never holds half a line.
  const off_t start = ::lseek(fd_, 0, SEEK_END);
  std::size_t written = 0;
  int writeError = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      writeError = n < 0 ? errno : EIO;
      break;
    }
    written += static_cast<std::size_t>(n);
  }
  // On disk before the lock is released: a file system that reports a full disk or quota late
  // (NFS) reports it here, while the line can still be cut back.
  if (!writeError && ::fdatasync(fd_) != 0 && errno != EINVAL) writeError = errno;
  std::string cutBack;
  if (writeError) {
    if (start < 0 || ::ftruncate(fd_, start) != 0)
      cutBack = "; and it could not be cut back to its last whole line (" + errnoText(start < 0 ? EIO : errno) + "): its last line may be partial";
  }
  lock.l_type = F_UNLCK;
  ::fcntl(fd_, F_SETLK, &lock);
  if (writeError) throw std::runtime_error("cannot append to the record \"" + path_ + "\": " + errnoText(writeError) + cutBack);
}

std::string shellQuote(const std::string& word) {
  if (!word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=/.,:%@#") == std::string::npos)
    return word;
  std::string out = "'";
  for (char c : word) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

std::string findSbatchScript(const std::string& explicitPath, const std::string& program) {
  std::error_code ec;
  if (!explicitPath.empty()) return fs::is_regular_file(explicitPath, ec) ? explicitPath : std::string();
  std::vector<fs::path> candidates;
  if (!program.empty()) candidates.push_back(fs::path(program).parent_path().parent_path() / "share/handfactory/farm/slurm/render.sbatch");
#ifdef HF_SOURCE_DIR
  candidates.push_back(fs::path(HF_SOURCE_DIR) / "farm/slurm/render.sbatch");
#endif
  for (const fs::path& candidate : candidates)
    if (fs::is_regular_file(candidate, ec)) return candidate.string();
  return {};
}

std::vector<std::string> sbatchCommand(const FarmSubmitOptions& options, const std::string& sbatchScript) {
  std::vector<std::string> command = {"sbatch", "--array=1-" + std::to_string(options.tasks)};
  const std::string jobName = options.jobName.empty() ? "handfactory-" + fs::path(options.script).stem().string() : options.jobName;
  command.push_back("--job-name=" + jobName);
  if (!options.partition.empty()) command.push_back("--partition=" + options.partition);
  if (!options.logs.empty()) command.push_back("--output=" + options.logs);
  if (options.wait) command.push_back("--wait");
  command.push_back(sbatchScript);
  command.push_back(options.script);
  command.insert(command.end(), options.renderArgs.begin(), options.renderArgs.end());
  if (!options.record.empty()) {
    command.push_back("--record");
    command.push_back(options.record);
  }
  return command;
}

int runFarmSubmit(const FarmSubmitOptions& given) {
  FarmSubmitOptions options = given;
  if (options.tasks < 1) {
    std::fprintf(stderr, "handfactory: error: --tasks must be at least 1\n");
    return kExitUsage;
  }
  for (const std::string& arg : options.renderArgs)
    if (arg == "--chunk" || arg.rfind("--chunk=", 0) == 0) {
      std::fprintf(stderr, "handfactory: error: farm submit: do not pass --chunk to the render: each array task takes its own chunk from Slurm\n");
      return kExitUsage;
    }
  // Errors surface here, at file:line:col, rather than in every one of the array's logs.
  script::SourceManager sources;
  script::Diagnostics diagnostics;
  script::loadScript(options.script, sources, diagnostics);
  const std::string messages = diagnostics.format(sources);
  if (!messages.empty()) std::fputs(messages.c_str(), stderr);
  if (diagnostics.hasErrors()) return kExitFailure;

  const std::string sbatchScript = findSbatchScript(options.sbatchScript, options.self);
  if (sbatchScript.empty()) {
    if (!options.sbatchScript.empty())
      std::fprintf(stderr, "handfactory: error: farm submit: no job script at '%s'\n", options.sbatchScript.c_str());
    else
      std::fprintf(stderr, "handfactory: error: farm submit: cannot find farm/slurm/render.sbatch (not installed next to the program, "
                           "nor in the source tree); pass --sbatch-script\n");
    return kExitFailure;
  }
  const std::vector<std::string> command = sbatchCommand(options, sbatchScript);
  // The job runs this very program, whatever PATH says on the compute nodes: HANDFACTORY goes to
  // sbatch in its environment, which sbatch exports to the job by default. (Not --export=ALL,...:
  // an explicit --export makes slurmd build the job's environment from a login shell of the user.)
  std::string printed = options.self.empty() ? std::string() : "HANDFACTORY=" + shellQuote(options.self);
  for (const std::string& word : command) printed += (printed.empty() ? "" : " ") + shellQuote(word);
  std::printf("%s\n", printed.c_str());
  std::fflush(stdout);
  if (options.dryRun) return kExitOk;

  const int status = runProgram(command, options.self.empty() ? std::vector<std::string>{} : std::vector<std::string>{"HANDFACTORY=" + options.self});
  if (status < 0) {
    std::fprintf(stderr, "handfactory: error: farm submit: cannot run sbatch (%s); is this a Slurm submit host?\n", errnoText(-status).c_str());
    return kExitFailure;
  }
  if (!options.wait || status != 0) return status;
  // sbatch --wait reports a failed task only while slurmctld still holds its record (MinJobAge):
  // in a long array an early failure can come back as success. The frames on disk are the truth.
  if (options.self.empty()) return status;
  std::vector<std::string> check = {options.self, "render", options.script};
  check.insert(check.end(), options.renderArgs.begin(), options.renderArgs.end());
  check.push_back("--list-missing");
  const int missing = runProgram(check, {});
  if (missing != 0) {
    std::fprintf(stderr, "handfactory: error: farm submit: the array has ended but frames are missing (above); submit the same command again "
                         "to render only those\n");
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace hf::app
