// What the program leaves on disk, checked to the end (issue 19): every file checked whole, frames
// and the record on a full disk (a real 200 KB tmpfs when the test may mount one, RLIMIT_FSIZE
// always), and what --skip-existing and --list-missing count as on disk.
#include "app/commands.h"
#include "image/file_check.h"
#include "image/image_io.h"
#include "output_test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sched.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdint>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::app;
using hf::image::Format;
using namespace hf::test;

namespace {

std::vector<nlohmann::json> readRecord(const fs::path& path) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));  // throws on a torn line
  return lines;
}


// The frames a `--list-missing` output names ("missing 3 of 40 frames: 1,5-6").
std::set<int> listedMissing(const std::string& output) {
  std::set<int> frames;
  const std::size_t colon = output.find("frames: ");
  if (output.find("missing ") == std::string::npos || colon == std::string::npos) return frames;
  std::string list = output.substr(colon + 8);
  list = list.substr(0, list.find('\n'));
  std::size_t start = 0;
  while (start < list.size()) {
    std::size_t comma = list.find(',', start);
    std::string part = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    std::size_t dash = part.find('-', 1);
    int first = std::stoi(part.substr(0, dash)), last = dash == std::string::npos ? first : std::stoi(part.substr(dash + 1));
    for (int f = first; f <= last; ++f) frames.insert(f);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return frames;
}

// The sizes of frames 1-3's EXRs and PNGs at kScene's settings, rendered without limits: the
// smallest EXR and the largest PNG.
struct FrameSizes {
  std::uintmax_t exr = 0, png = 0;
};
FrameSizes measureFrameSizes(const TempDir& dir, const fs::path& script, const std::string& resolution = "64x48") {
  const fs::path out = dir.path() / "measure";
  EXPECT_EQ(run({.args = {"render", script.string(), "-q", "-o", (out / "m.####").string(), "--frames", "1-3", "--resolution", resolution}}), 0);
  FrameSizes sizes{~std::uintmax_t{0}, 0};
  for (int frame = 1; frame <= 3; ++frame) {
    const std::string name = "m.000" + std::to_string(frame);
    sizes.exr = std::min(sizes.exr, fs::file_size(out / (name + ".exr")));
    sizes.png = std::max(sizes.png, fs::file_size(out / (name + ".png")));
  }
  fs::remove_all(out);
  return sizes;
}

}  // namespace

// --- whole files ---------------------------------------------------------------------------------

class WholeImageFile : public ::testing::Test {
 protected:
  void SetUp() override {
    hf::render::Frame frame;
    frame.width = 40;
    frame.height = 30;
    frame.channelNames = {"R", "G", "B", "A", "Z"};
    frame.pixels.resize(static_cast<std::size_t>(frame.width) * frame.height * frame.channelCount());
    for (std::size_t i = 0; i < frame.pixels.size(); ++i) frame.pixels[i] = static_cast<float>((i * 7919) % 1000) / 1000.0f;
    exr_ = dir_.path() / "f.exr";
    png_ = dir_.path() / "f.png";
    hf::image::writeFrame(frame, exr_, Format::Exr, {});
    hf::image::writeFrame(frame, png_, Format::Png, {});
  }
  // A copy of `from` cut to `bytes`.
  fs::path truncated(const fs::path& from, std::uintmax_t bytes) {
    const fs::path to = dir_.path() / ("cut_" + std::to_string(bytes) + "_" + from.filename().string());
    fs::copy_file(from, to, fs::copy_options::overwrite_existing);
    fs::resize_file(to, bytes);
    return to;
  }
  TempDir dir_;
  fs::path exr_, png_;
};

TEST_F(WholeImageFile, WrittenFramesAreWhole) {
  std::string problem;
  EXPECT_TRUE(hf::image::isWholeImageFile(exr_, Format::Exr, &problem)) << problem;
  EXPECT_TRUE(hf::image::isWholeImageFile(png_, Format::Png, &problem)) << problem;
}

TEST_F(WholeImageFile, EveryTruncationOfAnExrIsCaught) {
  const std::uintmax_t size = fs::file_size(exr_);
  ASSERT_GT(size, 1000u);
  for (std::uintmax_t bytes : {std::uintmax_t{0}, std::uintmax_t{3}, std::uintmax_t{8}, std::uintmax_t{100}, std::uintmax_t{4096} % size,
                               size / 2, size - 100, size - 1}) {
    std::string problem;
    EXPECT_FALSE(hf::image::isWholeImageFile(truncated(exr_, bytes), Format::Exr, &problem)) << bytes << " of " << size;
    EXPECT_FALSE(problem.empty()) << bytes;
  }
  // Every cut from the end of the header to the end of the file.
  for (std::uintmax_t bytes = 300; bytes < size; bytes += 97)
    EXPECT_FALSE(hf::image::isWholeImageFile(truncated(exr_, bytes), Format::Exr)) << bytes << " of " << size;
}

TEST_F(WholeImageFile, AnExrWithAnUnfinishedOffsetTableIsNotWhole) {
  // What OpenEXR leaves when it dies before its destructor rewrites the table: the placeholder zeros.
  std::string bytes = readText(exr_);
  // The table follows the header; its first entry points just past the table itself.
  const fs::path zeroed = dir_.path() / "zeroed.exr";
  bool changed = false;
  for (std::size_t at = 8; at + 8 <= bytes.size() && !changed; ++at) {
    std::uint64_t value = 0;
    std::memcpy(&value, bytes.data() + at, 8);
    if (value == at + 30 * 8) {
      std::fill(bytes.begin() + static_cast<std::ptrdiff_t>(at), bytes.begin() + static_cast<std::ptrdiff_t>(at + 30 * 8), '\0');
      changed = true;
    }
  }
  ASSERT_TRUE(changed) << "no line offset table found";
  writeText(zeroed, bytes);
  std::string problem;
  EXPECT_FALSE(hf::image::isWholeImageFile(zeroed, Format::Exr, &problem));
  EXPECT_NE(problem.find("offset"), std::string::npos) << problem;
}

TEST_F(WholeImageFile, EveryTruncationOfAPngIsCaughtAndSoAreImposters) {
  const std::uintmax_t size = fs::file_size(png_);
  for (std::uintmax_t bytes = 0; bytes < size; bytes += std::max<std::uintmax_t>(1, size / 50))
    EXPECT_FALSE(hf::image::isWholeImageFile(truncated(png_, bytes), Format::Png)) << bytes << " of " << size;
  EXPECT_FALSE(hf::image::isWholeImageFile(truncated(png_, size - 1), Format::Png));
  std::string problem;
  EXPECT_FALSE(hf::image::isWholeImageFile(png_, Format::Exr, &problem)) << "a PNG is not an EXR";
  EXPECT_FALSE(hf::image::isWholeImageFile(exr_, Format::Png, &problem)) << "an EXR is not a PNG";
  EXPECT_FALSE(hf::image::isWholeImageFile(dir_.path() / "absent.png", Format::Png, &problem));
  EXPECT_FALSE(hf::image::isWholeImageFile(dir_.path(), Format::Png, &problem)) << "a directory";
  EXPECT_NE(problem.find("not a regular file"), std::string::npos) << problem;
  const fs::path fifo = dir_.path() / "fifo.png";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  EXPECT_FALSE(hf::image::isWholeImageFile(fifo, Format::Png, &problem)) << "a FIFO, without blocking";
}

// --- a full disk: RLIMIT_FSIZE (any user) --------------------------------------------------------

// Writes past the limit fail with EFBIG: every EXR (larger than the limit) fails, the PNGs are
// written; the frames are errors naming the file and the OS's reason, the record says failed, the
// exit status is 1, nothing at a final name is cut short, and a later run renders them. The
// frames are small: a whole EXR fits in the stream buffer OpenEXR flushes from its destructor,
// which swallows the error (the old writer renamed a 1 KB cut of it into place and exited 0).
TEST(FullDisk, FileSizeLimitFailsEveryExrFrameAndNothingIsRenamed) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kScene);
  const FrameSizes sizes = measureFrameSizes(dir, script, "16x12");
  ASSERT_LT(sizes.exr, 8192u);
  ASSERT_GT(sizes.exr, 4 * sizes.png);
  const fs::path out = dir.path() / "out";
  const std::string pattern = (out / "f.####").string();
  const fs::path record = dir.path() / "record.jsonl";
  std::string log;
  const int status =
      run({.args = {"render", script.string(), "-q", "-o", pattern, "--frames", "1-3", "--resolution", "16x12", "--record", record.string()},
           .fileSizeLimit = sizes.exr / 2},
          &log);
  EXPECT_EQ(status, kExitFailure) << log;
  EXPECT_NE(log.find("cannot write \"" + (out / "f.0003.exr").string() + "\""), std::string::npos) << log;
  EXPECT_NE(log.find(std::strerror(EFBIG)), std::string::npos) << log;
  EXPECT_NE(log.find("3 of 3 frames failed"), std::string::npos) << log;
  for (int frame = 1; frame <= 3; ++frame) EXPECT_FALSE(fs::exists(out / ("f.000" + std::to_string(frame) + ".exr"))) << frame;
  expectOnlyWholeImages(out);
  const std::vector<nlohmann::json> lines = readRecord(record);
  ASSERT_EQ(lines.size(), 3u);
  for (const nlohmann::json& line : lines) {
    EXPECT_EQ(line["status"], "failed") << line.dump();
    EXPECT_NE(line["error"].get<std::string>().find(std::strerror(EFBIG)), std::string::npos) << line.dump();
    EXPECT_TRUE(line["files"].empty()) << line.dump();
  }

  std::string listing;
  EXPECT_EQ(run({.args = {"render", script.string(), "-q", "-o", pattern, "--frames", "1-3", "--list-missing"}}, &listing), kExitFailure);
  EXPECT_EQ(listedMissing(listing), (std::set<int>{1, 2, 3})) << listing;
  std::string resumed;
  EXPECT_EQ(run({.args = {"render", script.string(), "-o", pattern, "--frames", "1-3", "--resolution", "16x12", "--skip-existing"}}, &resumed), kExitOk)
      << resumed;
  EXPECT_EQ(resumed.find("exists, skipped"), std::string::npos) << resumed;
  expectOnlyWholeImages(out);
  EXPECT_EQ(filesIn(out).size(), 6u);
}

// A PNG's writer reports success at close whatever happened: the frame must fail all the same.
TEST(FullDisk, FileSizeLimitFailsPngFrames) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kScene);
  const FrameSizes sizes = measureFrameSizes(dir, script);
  const fs::path out = dir.path() / "out";
  const fs::path record = dir.path() / "record.jsonl";
  std::string log;
  EXPECT_EQ(run({.args = {"render", script.string(), "-q", "-o", (out / "f.####.png").string(), "--frames", "1-3", "--record", record.string()},
                 .fileSizeLimit = sizes.png / 2},
                &log),
            kExitFailure)
      << log;
  EXPECT_NE(log.find("cannot write \"" + (out / "f.0002.png").string() + "\": " + std::strerror(EFBIG)), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out / "f.0001.png"));
  EXPECT_FALSE(fs::exists(out / "f.0003.png"));
  expectOnlyWholeImages(out);
  for (const nlohmann::json& line : readRecord(record)) EXPECT_EQ(line["status"], "failed") << line.dump();
}

// The record itself past the limit: each append fails whole (no partial line), which is an error.
TEST(FullDisk, FileSizeLimitOnTheRecordIsAnErrorAndLeavesNoPartialLine) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kScene);
  const fs::path record = dir.path() / "record.jsonl";
  const std::string earlier = R"({"frame":0,"status":"skipped","files":[],"seconds":0,"error":""})";
  std::string text;
  while (text.size() < 20000) text += earlier + "\n";
  writeText(record, text);
  std::string log;
  EXPECT_EQ(run({.args = {"render", script.string(), "-q", "-o", (dir.path() / "out" / "f.####.png").string(), "--frames", "1-2", "--record",
                          record.string()},
                 .fileSizeLimit = text.size() + 100},
                &log),
            kExitFailure)
      << log;
  EXPECT_NE(log.find("cannot append to the record"), std::string::npos) << log;
  EXPECT_NE(log.find(std::strerror(EFBIG)), std::string::npos) << log;
  const std::string after = readText(record);
  ASSERT_GE(after.size(), text.size());
  EXPECT_EQ(after.back(), '\n');
  EXPECT_NO_THROW(readRecord(record));
  EXPECT_LE(readRecord(record).size(), text.size() / (earlier.size() + 1));  // no new line fits
}

// --- a full disk: a real 200 KB tmpfs (root, in a private mount namespace) -----------------------

namespace {
// A process holding a private mount namespace with a tmpfs at `mountPoint`; the test runs the CLI
// in that namespace (setns) and looks at its files through /proc/<pid>/root.
class TmpfsNamespace {
 public:
  TmpfsNamespace(const fs::path& mountPoint, const std::string& options) : mountPoint_(mountPoint) {
    int ready[2];
    if (pipe(ready) != 0) return;
    const std::string target = mountPoint.string();
    pid_ = fork();
    if (pid_ == 0) {
      close(ready[0]);
      char ok = 0;
      if (unshare(CLONE_NEWNS) == 0 && mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) == 0 &&
          mount("tmpfs", target.c_str(), "tmpfs", 0, options.c_str()) == 0)
        ok = 1;
      if (write(ready[1], &ok, 1) != 1) _exit(1);
      if (!ok) _exit(1);
      pause();
      _exit(0);
    }
    close(ready[1]);
    char ok = 0;
    if (pid_ > 0 && read(ready[0], &ok, 1) == 1 && ok) {
      namespaceFd_ = open(("/proc/" + std::to_string(pid_) + "/ns/mnt").c_str(), O_RDONLY | O_CLOEXEC);
    }
    close(ready[0]);
  }
  ~TmpfsNamespace() {
    if (namespaceFd_ >= 0) close(namespaceFd_);
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool ok() const { return namespaceFd_ >= 0; }
  int fd() const { return namespaceFd_; }
  // The mount point as this process sees into the namespace.
  fs::path view() const { return fs::path("/proc/" + std::to_string(pid_) + "/root") / mountPoint_.relative_path(); }
  // Grows the tmpfs (mount -o remount), from a child in the namespace.
  bool resize(const std::string& options) const {
    const std::string target = mountPoint_.string();
    const pid_t child = fork();
    if (child == 0) {
      if (setns(namespaceFd_, CLONE_NEWNS) != 0) _exit(1);
      _exit(mount("tmpfs", target.c_str(), "tmpfs", MS_REMOUNT, options.c_str()) == 0 ? 0 : 1);
    }
    return finish(child, 10) == 0;
  }

 private:
  fs::path mountPoint_;
  pid_t pid_ = -1;
  int namespaceFd_ = -1;
};
}  // namespace

TEST(FullDisk, TmpfsOf200KilobytesFailsTheFramesThatDoNotFit) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to mount a tmpfs (the RLIMIT_FSIZE tests cover the rest)";
  TempDir dir;
  const fs::path mountPoint = dir.path() / "small";
  fs::create_directories(mountPoint);
  TmpfsNamespace tmpfs(mountPoint, "size=200k");
  if (!tmpfs.ok()) GTEST_SKIP() << "cannot mount a tmpfs in a private mount namespace here";
  const fs::path script = dir.write("shot.hf", kScene);
  // Relative names in the tmpfs: the record and the frames share the 200 KB.
  Child how{.args = {"render", script.string(), "-q", "-o", "f.####", "--frames", "1-40", "--record", "record.jsonl"},
            .mountNamespace = tmpfs.fd(),
            .workingDirectory = mountPoint};
  std::string log;
  EXPECT_EQ(run(how, &log), kExitFailure) << log;
  EXPECT_NE(log.find(std::strerror(ENOSPC)), std::string::npos) << log;
  const fs::path view = tmpfs.view();
  ASSERT_TRUE(fs::exists(view / "f.0001.exr")) << "the first frame fits";
  expectOnlyWholeImages(view);

  // Every frame is either whole on disk (both files) and recorded as rendered, or failed.
  std::map<int, std::string> statusOf;
  for (const nlohmann::json& line : readRecord(view / "record.jsonl")) statusOf[line["frame"].get<int>()] = line["status"].get<std::string>();
  std::set<int> notOnDisk;
  for (int frame = 1; frame <= 40; ++frame) {
    char name[32];
    std::snprintf(name, sizeof name, "f.%04d", frame);
    const bool whole = fs::exists(view / (std::string(name) + ".exr")) && fs::exists(view / (std::string(name) + ".png"));
    if (!whole) notOnDisk.insert(frame);
    if (statusOf.count(frame)) {
      EXPECT_EQ(statusOf[frame], whole ? "rendered" : "failed") << frame;
    }
  }
  EXPECT_GE(notOnDisk.size(), 30u);
  const std::size_t failures = std::count_if(statusOf.begin(), statusOf.end(), [](const auto& s) { return s.second == "failed"; });
  EXPECT_GT(failures, 0u) << "a failed line fits somewhere";

  how.args = {"render", script.string(), "-q", "-o", "f.####", "--frames", "1-40", "--list-missing"};
  std::string listing;
  EXPECT_EQ(run(how, &listing), kExitFailure);
  EXPECT_EQ(listedMissing(listing), notOnDisk) << listing;

  // Room again: --skip-existing renders exactly the frames that are not whole.
  ASSERT_TRUE(tmpfs.resize("size=8m"));
  how.args = {"render", script.string(), "-o", "f.####", "--frames", "1-40", "--skip-existing"};
  std::string resumed;
  EXPECT_EQ(run(how, &resumed), kExitOk) << resumed;
  std::size_t skipped = 0;
  for (std::size_t at = resumed.find("exists, skipped"); at != std::string::npos; at = resumed.find("exists, skipped", at + 1)) ++skipped;
  EXPECT_EQ(skipped, 40 - notOnDisk.size()) << resumed;
  expectOnlyWholeImages(view);
  how.args = {"render", script.string(), "-q", "-o", "f.####", "--frames", "1-40", "--list-missing"};
  EXPECT_EQ(run(how, &listing), kExitOk) << listing;
}

// --- what --skip-existing and --list-missing count ----------------------------------------------

// What the old writer left behind on a full disk (a 0-byte PNG, an EXR cut at 4096 bytes) and other
// imposters are not frames on disk.
TEST(OnDisk, CutFilesAreMissingAndAreRenderedAgain) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kScene);
  const fs::path out = dir.path() / "out";
  const std::string pattern = (out / "f.####").string();
  ASSERT_EQ(run({.args = {"render", script.string(), "-q", "-o", pattern, "--frames", "1-8"}}), 0);
  fs::resize_file(out / "f.0002.png", 0);
  fs::resize_file(out / "f.0003.exr", 4096);
  fs::resize_file(out / "f.0004.exr", fs::file_size(out / "f.0004.exr") - 1);
  fs::remove(out / "f.0005.png");
  fs::create_directory(out / "f.0005.png");  // a directory is not a frame
  writeText(out / "f.0006.exr", "x");
  fs::remove(out / "f.0007.exr");
  mkfifo((out / "f.0007.exr").c_str(), 0644);  // a FIFO, which must not block the listing
  fs::copy_file(out / "f.0001.png", out / "f.0008.exr", fs::copy_options::overwrite_existing);  // a PNG under an EXR's name
  std::string listing;
  EXPECT_EQ(run({.args = {"render", script.string(), "-q", "-o", pattern, "--frames", "1-8", "--list-missing"}}, &listing, 10), kExitFailure);
  EXPECT_NE(listing.find("missing 7 of 8 frames: 2-8"), std::string::npos) << listing;
  fs::remove(out / "f.0005.png");
  fs::remove(out / "f.0007.exr");
  std::string resumed;
  EXPECT_EQ(run({.args = {"render", script.string(), "-o", pattern, "--frames", "1-8", "--skip-existing"}}, &resumed, 20), kExitOk) << resumed;
  EXPECT_NE(resumed.find("frame 1: exists, skipped"), std::string::npos) << resumed;
  EXPECT_NE(resumed.find("is not whole"), std::string::npos) << resumed;
  for (int frame = 2; frame <= 8; ++frame) EXPECT_NE(resumed.find("frame " + std::to_string(frame) + ": "), std::string::npos) << frame;
  EXPECT_EQ(resumed.find("frame 2: exists"), std::string::npos) << resumed;
  expectOnlyWholeImages(out);
  EXPECT_EQ(run({.args = {"render", script.string(), "-q", "-o", pattern, "--frames", "1-8", "--list-missing"}}, &listing), kExitOk) << listing;
}

// The listing reads the folder once: names must match the pattern exactly (padding, negative
// frames, numbers wider than the run of '#').
TEST(OnDisk, ListMissingMatchesNamesExactly) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kScene);
  const fs::path out = dir.path() / "out";
  ASSERT_EQ(run({.args = {"render", script.string(), "-q", "-o", (out / "g.##.png").string(), "--frames=-3,5,123"}}), 0);
  ASSERT_TRUE(fs::exists(out / "g.-3.png"));
  ASSERT_TRUE(fs::exists(out / "g.05.png"));
  ASSERT_TRUE(fs::exists(out / "g.123.png"));
  fs::copy_file(out / "g.05.png", out / "g.005.png");   // not frame 5 for '##'
  fs::copy_file(out / "g.05.png", out / "g.6.png");     // not frame 6 either
  fs::copy_file(out / "g.05.png", out / "xg.07.png");   // another prefix
  fs::copy_file(out / "g.05.png", out / "g.08.png.bak");
  std::string listing;
  EXPECT_EQ(run({.args = {"render", script.string(), "-q", "-o", (out / "g.##.png").string(), "--frames=-3-8,123", "--list-missing"}}, &listing),
            kExitFailure);
  EXPECT_NE(listing.find("missing 10 of 13 frames: -2-4,6-8"), std::string::npos) << listing;
  // A folder that does not exist: everything is missing.
  EXPECT_EQ(run({.args = {"render", script.string(), "-q", "-o", (dir.path() / "none" / "h.####").string(), "--frames", "1-3", "--list-missing"}},
                &listing),
            kExitFailure);
  EXPECT_NE(listing.find("missing 3 of 3 frames: 1-3"), std::string::npos) << listing;
}
