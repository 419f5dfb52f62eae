// Render farms: the pieces of `handfactory render` that let one shot be split over many machines
// (--chunk, the Slurm array environment, the per-frame record), and `handfactory farm submit`.
// docs/farm.md is the user's guide.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hf::app {

// The `index`-th (1-based) of `count` slices of a shot's frames.
struct Chunk {
  int index = 1;
  int count = 1;
};

// "i/n" with 1 <= i <= n <= 1000000, digits only. nullopt with `error` set otherwise.
std::optional<Chunk> parseChunk(std::string_view text, std::string* error);

// The chunk's frames: slice i of n holds frames[floor((i-1)F/n) .. floor(iF/n)) of the F frames,
// so the slices are contiguous, in order, cover every frame once, and differ in size by at most
// one frame. A slice is empty when there are more slices than frames.
std::vector<int> framesOfChunk(const std::vector<int>& frames, Chunk chunk);

// Reads one environment variable: nullptr when it is not set. Tests pass their own.
using Environment = std::function<const char*(const char* name)>;
// The process's environment (std::getenv).
Environment processEnvironment();

// The chunk of a Slurm array task, from SLURM_ARRAY_TASK_ID with SLURM_ARRAY_TASK_MIN (default
// 1 when absent), SLURM_ARRAY_TASK_STEP (default 1) and SLURM_ARRAY_TASK_COUNT, or
// MAX - MIN + 1 (over STEP) when COUNT is absent: task MIN is chunk 1, MIN + STEP chunk 2, and so
// on. nullopt without `error` outside an array task (no SLURM_ARRAY_TASK_ID); nullopt with `error`
// when the variables are malformed or do not describe a regular array (e.g. --array=1,4,9 with
// no uniform step): pass --chunk then.
std::optional<Chunk> chunkFromSlurm(const Environment& environment, std::string* error);

// One line of the per-frame record (--record FILE), as JSON:
//   {"frame":12,"status":"rendered","files":[{"path":"f.0012.exr","bytes":1234,"sha256":"9f…"}],
//    "seconds":1.52,"finished":"2026-12-14T13:02:11Z","host":"node07","job":"4711","task":"3",
//    "chunk":"3/4","error":""}
// status: "rendered", "skipped" (its files existed: --skip-existing) or "failed" (see "error").
// "files" lists what is on disk for the frame (none for a failed frame); "sha256" is the digest of
// the file's bytes as `sha256sum` prints it, for a rendered frame (a skipped frame's files are not
// read again: their digest is in the line of the run that rendered them, and "sha256" is "");
// "seconds" is the frame's render and write time (0 when skipped); "job" and "task" are SLURM_ARRAY_JOB_ID (else SLURM_JOB_ID) and
// SLURM_ARRAY_TASK_ID, empty outside Slurm.
struct FileDigest {
  std::string path;
  std::uint64_t bytes = 0;
  std::string sha256;  // lower-case hex
};
struct FrameRecord {
  int frame = 0;
  std::string status;
  std::vector<FileDigest> files;
  double seconds = 0;
  std::string error;
};

// The SHA-256 of a file's bytes, and its size. Throws std::runtime_error naming the file when it
// cannot be read.
FileDigest digestFile(const std::string& path);

// Appends records to one JSON-lines file that many processes, on many machines, append to at once:
// each line is one write(2) under an exclusive fcntl lock on the file (which NFS forwards to its
// lock manager, unlike O_APPEND alone), so lines never interleave; a write that fails part-way is
// cut back off, so no line is ever torn.
class RecordLog {
 public:
  // Opens (creating, mode 0644, and creating missing parent directories) `path` for appending.
  // Throws std::runtime_error naming the file on failure, and when it is not a regular file (a
  // FIFO is refused without blocking). `environment` supplies the host and
  // Slurm fields.
  RecordLog(const std::string& path, const Environment& environment, std::optional<Chunk> chunk);
  ~RecordLog();
  RecordLog(const RecordLog&) = delete;
  RecordLog& operator=(const RecordLog&) = delete;

  // The record as its JSON line (no newline), with this log's host, job, task and chunk.
  std::string line(const FrameRecord& record) const;
  // Writes the line, then fdatasync(2)s it, under the lock. Throws std::runtime_error naming the
  // file and the OS's reason when any of it fails; the file is then cut back to where the line
  // began (the message says so in the unlikely case that this fails too).
  void append(const FrameRecord& record);

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
  std::string host_, job_, task_, chunk_;
};

struct FarmSubmitOptions {
  std::string script;                   // the .hf script (checked before anything is submitted)
  int tasks = 0;                        // --tasks N: the array is 1-N, one chunk per task
  std::string partition;                // --partition; empty: the cluster's default
  std::string sbatchScript;             // --sbatch-script; empty: the installed or source tree's
                                        // farm/slurm/render.sbatch
  std::string record;                   // --record FILE; empty: none
  std::string jobName;                  // --job-name; empty: handfactory-<script stem>
  std::string logs;                     // --logs PATTERN for sbatch --output; empty: the job script's
  bool wait = false;                    // --wait: sbatch --wait (exits when the whole array ended)
  bool dryRun = false;                  // --dry-run: print the command, run nothing
  std::vector<std::string> renderArgs;  // after "--": passed to `handfactory render`
  std::string self;                     // this program's path: the job runs it (HANDFACTORY)
};

// The sbatch command line that submits `options` (argv, unquoted).
std::vector<std::string> sbatchCommand(const FarmSubmitOptions& options, const std::string& sbatchScript);

// `handfactory farm submit`: checks the script, prints the sbatch command (shell-quoted, after
// the HANDFACTORY=<self> it sets in sbatch's environment for the job) on stdout, runs it (unless
// --dry-run) and returns its exit status. With --wait, once sbatch returns 0, it also runs
// `<self> render SCRIPT RENDER_ARGS --list-missing` and returns 1 when a frame is missing. 1 when
// the script has errors or sbatch cannot be started, 2 for bad options.
int runFarmSubmit(const FarmSubmitOptions& options);

// The job script: `explicitPath` when given, else share/handfactory/farm/slurm/render.sbatch next
// to the installed `program` (<prefix>/bin/handfactory), else the source tree's. Empty when none
// exists.
std::string findSbatchScript(const std::string& explicitPath, const std::string& program);

// `word` quoted for a POSIX shell when it needs it (printed commands can be pasted).
std::string shellQuote(const std::string& word);

}  // namespace hf::app
