// handfactory movie: a frame sequence as an H.264 MP4, through Debian's ffmpeg program fed raw
// RGB frames on a pipe (docs/cli.md, "movie").
#include "app/commands.h"
#include "app/frame_sequence.h"
#include "app/progress.h"
#include "image/temporary_files.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace hf::app {

namespace fs = std::filesystem;

namespace {

std::string named(const fs::path& path) { return quotedPath(path); }
std::string errnoText(int error) { return std::error_code(error, std::generic_category()).message(); }

// `program` found on PATH as execvp would find it, or "" when it is not there.
std::string findOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::string folders = path ? path : "/usr/local/bin:/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= folders.size()) {
    const std::size_t end = std::min(folders.find(':', start), folders.size());
    const std::string folder = end > start ? folders.substr(start, end - start) : ".";
    const std::string candidate = folder + "/" + program;
    if (::access(candidate.c_str(), X_OK) == 0 && fs::is_regular_file(candidate)) return candidate;
    start = end + 1;
  }
  return {};
}

}  // namespace

std::string frameRateText(double fps) {
  if (std::abs(fps - std::round(fps)) < 1e-9) return std::to_string(std::llround(fps));
  const double ntsc = fps * 1001.0 / 1000.0;  // 23.976, 29.97, 59.94: n * 1000 / 1001
  if (std::abs(ntsc - std::round(ntsc)) < 0.0005) return std::to_string(std::llround(ntsc) * 1000) + "/1001";
  return std::to_string(std::llround(fps * 1000.0)) + "/1000";
}

namespace {

// Odd sizes (which yuv420p cannot hold) grow by one column and/or row, copies of the last.
void padToEven(ReviewImage& image) {
  const int width = image.width + image.width % 2, height = image.height + image.height % 2;
  if (width == image.width && height == image.height) return;
  std::vector<std::uint8_t> padded(static_cast<std::size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* src = image.rgb.data() + static_cast<std::size_t>(std::min(y, image.height - 1)) * image.width * 3;
    std::uint8_t* dst = padded.data() + static_cast<std::size_t>(y) * width * 3;
    std::memcpy(dst, src, static_cast<std::size_t>(image.width) * 3);
    if (width > image.width) std::memcpy(dst + image.width * 3, src + (image.width - 1) * 3, 3);  // the last column again
  }
  image.rgb = std::move(padded);
  image.width = width;
  image.height = height;
}

// The burnt-in frame number's font size: a sixteenth of the picture's height, 10 pixels at least.
int burnInSize(int height) { return std::max(10, height / 16); }

// The ffmpeg child: its stdin pipe and its log (stderr, an unlinked temporary file).
class Encoder {
 public:
  Encoder(const std::string& program, const std::vector<std::string>& args) {
    char logName[] = "/tmp/handfactory-ffmpeg-XXXXXX";
    log_ = ::mkstemp(logName);
    if (log_ < 0) throw SequenceError("cannot create a log file for ffmpeg: " + errnoText(errno));
    ::unlink(logName);
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw SequenceError("cannot open a pipe to ffmpeg: " + errnoText(errno));
    std::vector<char*> argv;
    std::vector<std::string> copy = args;
    argv.push_back(const_cast<char*>(program.c_str()));
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ < 0) throw SequenceError("cannot start ffmpeg: " + errnoText(errno));
    if (pid_ == 0) {
      // A handfactory that dies (a signal that ends it at once) takes the encoder with it.
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(127);
      const int null = ::open("/dev/null", O_WRONLY);
      ::dup2(fds[0], STDIN_FILENO);
      ::dup2(null, STDOUT_FILENO);
      ::dup2(log_, STDERR_FILENO);
      ::signal(SIGPIPE, SIG_DFL);  // ignored in handfactory while it writes (IgnoreSigpipe), not in ffmpeg
      ::execv(program.c_str(), argv.data());
      ::_exit(127);
    }
    ::close(fds[0]);
    in_ = fds[1];
  }
  ~Encoder() {
    if (in_ >= 0) ::close(in_);
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status;
      ::waitpid(pid_, &status, 0);
    }
    if (log_ >= 0) ::close(log_);
  }
  Encoder(const Encoder&) = delete;
  Encoder& operator=(const Encoder&) = delete;

  // Writes all of `bytes`; false when ffmpeg stopped reading (it failed: finish() says why).
  bool write(const std::vector<std::uint8_t>& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(in_, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      done += static_cast<std::size_t>(n);
    }
    return true;
  }
  // Closes the pipe and waits: "" when ffmpeg exited 0, else why not (its last log lines).
  std::string finish() {
    ::close(in_);
    in_ = -1;
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return {};
    std::string why = WIFEXITED(status) ? "ffmpeg exited " + std::to_string(WEXITSTATUS(status)) : "ffmpeg was killed by signal " + std::to_string(WTERMSIG(status));
    std::string text(4096, '\0');
    const off_t size = ::lseek(log_, 0, SEEK_END);
    const off_t from = std::max<off_t>(0, size - static_cast<off_t>(text.size()));
    const ssize_t n = ::pread(log_, text.data(), text.size(), from);
    text.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    if (!text.empty()) why += ": " + text;
    return why;
  }

 private:
  pid_t pid_ = -1;
  int in_ = -1;
  int log_ = -1;
};

// SIGPIPE ignored while it lives: a write to an ffmpeg that has exited fails with EPIPE instead of
// killing handfactory.
class IgnoreSigpipe {
 public:
  IgnoreSigpipe() { previous_ = std::signal(SIGPIPE, SIG_IGN); }
  ~IgnoreSigpipe() { std::signal(SIGPIPE, previous_); }
  IgnoreSigpipe(const IgnoreSigpipe&) = delete;
  IgnoreSigpipe& operator=(const IgnoreSigpipe&) = delete;

 private:
  void (*previous_)(int) = SIG_DFL;
};

std::vector<std::string> ffmpegArguments(int width, int height, const std::string& rate, const fs::path& temporary) {
  return {"-hide_banner", "-nostats", "-loglevel", "error",
          "-f", "rawvideo", "-pixel_format", "rgb24", "-video_size", std::to_string(width) + "x" + std::to_string(height),
          "-framerate", rate, "-i", "pipe:0",
          // Rec. 709 matrix, limited range (what browsers and QuickTime assume for HD), tagged so.
          "-vf", "scale=out_color_matrix=bt709:out_range=tv,format=yuv420p",
          "-c:v", "libx264", "-preset", "medium", "-crf", "18", "-pix_fmt", "yuv420p",
          "-color_primaries", "bt709", "-color_trc", "bt709", "-colorspace", "bt709", "-color_range", "tv",
          "-movflags", "+faststart", "-f", "mp4", "-y", temporary.string()};
}

// One pass over the frames, each read, checked against the first, padded, labelled and piped to
// ffmpeg; every way out but the last removes the temporary (and kills ffmpeg).
int encodeMovie(const MovieOptions& options, const std::vector<SequenceFrame>& frames, const std::string& ffmpeg) {
  const fs::path output = options.output;
  ReviewImage first = readReviewImage(frames.front().path);
  const int sourceWidth = first.width, sourceHeight = first.height;

  double fps = options.fps;
  std::string rateNote = "--fps";
  if (fps <= 0) {
    const std::optional<double> recorded = sequenceFramesPerSecond(frames.front().path);
    fps = recorded.value_or(24.0);
    rateNote = recorded ? "the frames' script FPS" : "the default: the frames record no FPS";
  }
  const std::string rate = frameRateText(fps);
  const int width = sourceWidth + sourceWidth % 2, height = sourceHeight + sourceHeight % 2;
  if (options.burnIn) (void)labelFont();  // a missing font is an error before anything is written

  prepareOutput(output);
  const fs::path temporary = temporaryBeside(output);
  image::TemporaryFile listed(temporary.c_str());
  {
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw SequenceError("cannot write " + named(output) + ": " + errnoText(errno));
    ::close(fd);
  }
  struct RemoveUnlessKept {
    const fs::path& path;
    bool keep = false;
    ~RemoveUnlessKept() {
      std::error_code ignored;
      if (!keep) fs::remove(path, ignored);
    }
  } cleanup{temporary};

  if (!options.quiet)
    std::fprintf(stderr, "movie: %zu frames (%d to %d) of %dx%d%s at %s fps (%s) -> %s\n", frames.size(), frames.front().frame,
                 frames.back().frame, sourceWidth, sourceHeight,
                 width != sourceWidth || height != sourceHeight ? (" padded to " + std::to_string(width) + "x" + std::to_string(height)).c_str() : "",
                 rate.c_str(), rateNote.c_str(), output.c_str());
  Progress progress(static_cast<int>(frames.size()), ::isatty(STDERR_FILENO) == 1, options.quiet);
  IgnoreSigpipe ignoreSigpipe;
  Encoder encoder(ffmpeg, ffmpegArguments(width, height, rate, temporary));
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto start = std::chrono::steady_clock::now();
    ReviewImage image = i == 0 ? std::move(first) : readReviewImage(frames[i].path);
    if (image.width != sourceWidth || image.height != sourceHeight)
      throw SequenceError("frame " + std::to_string(frames[i].frame) + " (" + named(frames[i].path) + ") is " + std::to_string(image.width) +
                          "x" + std::to_string(image.height) + ", the first frame " + std::to_string(sourceWidth) + "x" +
                          std::to_string(sourceHeight) + ": a movie's frames are all one size");
    padToEven(image);
    if (options.burnIn) {  // bottom left, half the font size in from the edges
      const int size = burnInSize(height);
      drawLabel(image, size / 2, height - labelBox("0", size).second - size / 2, std::to_string(frames[i].frame), size);
    }
    if (!encoder.write(image.rgb)) {
      const std::string why = encoder.finish();
      throw SequenceError("cannot encode " + named(output) + " at frame " + std::to_string(frames[i].frame) + ": " +
                          (why.empty() ? "ffmpeg stopped reading" : why));
    }
    progress.rendered(frames[i].frame, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), output.string());
  }
  progress.finish();
  if (const std::string why = encoder.finish(); !why.empty()) throw SequenceError("cannot encode " + named(output) + ": " + why);
  commitTemporary(temporary, output);
  cleanup.keep = true;
  if (!options.quiet) std::fprintf(stderr, "movie: wrote %s (%zu frames, H.264 yuv420p %dx%d, %s fps)\n", output.c_str(), frames.size(), width, height, rate.c_str());
  return kExitOk;
}

}  // namespace

int runMovie(const MovieOptions& options) {
  try {
    if (!(options.fps == 0 || (std::isfinite(options.fps) && options.fps > 0)))
      throw std::invalid_argument("--fps must be a positive number of frames per second");
    const std::vector<SequenceFrame> frames = findSequence(options.pattern, options.frames);
    const std::string ffmpeg = findOnPath("ffmpeg");
    if (ffmpeg.empty()) throw SequenceError("the ffmpeg program is not on PATH (Debian package ffmpeg; bash tools/setup.sh installs it)");
    return encodeMovie(options, frames, ffmpeg);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "handfactory: error: %s\n", e.what());
    return kExitUsage;
  } catch (const SequenceError& e) {
    std::fprintf(stderr, "handfactory: error: %s\n", e.what());
    return kExitFailure;
  }
}

}  // namespace hf::app
