// Render-farm support without a farm: --chunk and its slices, the Slurm array environment, the
// per-frame JSON-lines record (appended by many processes at once), frame failures that do not
// stop a chunk, and `farm submit` up to the point where it runs sbatch. The real Slurm cluster
// test is tests/farm/slurm_test.sh.
#include "app/commands.h"
#include "app/farm.h"
#include "app/frame_list.h"
#include "cli_test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::app;

namespace {

using hf::test::Captured;
using hf::test::render;
using hf::test::runCli;
using hf::test::TempDir;

const char* kSmallScene =
    "RESOLUTION 32 24\n"
    "SAMPLES 1\n"
    "OBJECT ground PLANE 10\n"
    "OBJECT ball SPHERE 0.5 AT 0 0.5 0 COLOR 0.8 0.3 0.2\n"
    "CAMERA EYE 1 1 1 0 1.5 4\n"
    "CAMERA EYE 8 8 1 1 1.5 4\n";

Environment fakeEnvironment(std::map<std::string, std::string> values) {
  return [values = std::move(values)](const char* name) -> const char* {
    auto it = values.find(name);
    return it == values.end() ? nullptr : it->second.c_str();
  };
}

std::vector<nlohmann::json> readRecord(const fs::path& path) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));  // throws on a torn line
  return lines;
}


}  // namespace

// --- --chunk ------------------------------------------------------------------------------------

TEST(Chunk, ParsesIOverN) {
  std::string error;
  auto chunk = parseChunk("3/8", &error);
  ASSERT_TRUE(chunk) << error;
  EXPECT_EQ(chunk->index, 3);
  EXPECT_EQ(chunk->count, 8);
  ASSERT_TRUE(parseChunk("1/1", &error));
  ASSERT_TRUE(parseChunk("1000000/1000000", &error));
}

TEST(Chunk, RefusesEverythingElse) {
  for (const char* bad : {"", "3", "3/", "/3", "0/3", "4/3", "1/0", "0/0", "-1/3", "+1/3", " 1/3", "1/3 ", "1/3x", "a/b", "1.5/3",
                          "1//3", "1/3/4", "1/1000001", "99999999999999999999/1", "2/99999999999999999999"}) {
    std::string error;
    EXPECT_FALSE(parseChunk(bad, &error)) << bad;
    EXPECT_NE(error.find("--chunk must be i/n"), std::string::npos) << bad << ": " << error;
  }
}

TEST(Chunk, SlicesAreContiguousBalancedAndCoverEveryFrameOnce) {
  for (int frameCount = 0; frameCount <= 40; ++frameCount) {
    std::vector<int> frames;
    for (int f = 0; f < frameCount; ++f) frames.push_back(100 + 3 * f);  // any ascending list
    for (int count = 1; count <= 45; ++count) {
      std::vector<int> joined;
      std::size_t smallest = frames.size(), largest = 0;
      for (int index = 1; index <= count; ++index) {
        const std::vector<int> slice = framesOfChunk(frames, {index, count});
        smallest = std::min(smallest, slice.size());
        largest = std::max(largest, slice.size());
        joined.insert(joined.end(), slice.begin(), slice.end());
      }
      EXPECT_EQ(joined, frames) << frameCount << " frames in " << count;
      EXPECT_LE(largest - std::min(smallest, largest), 1u) << frameCount << " frames in " << count;
    }
  }
  // The documented example: 8 frames in 3 slices are 2, 3 and 3 frames.
  const std::vector<int> eight = {1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_EQ(framesOfChunk(eight, {1, 3}), (std::vector<int>{1, 2}));
  EXPECT_EQ(framesOfChunk(eight, {2, 3}), (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(framesOfChunk(eight, {3, 3}), (std::vector<int>{6, 7, 8}));
  EXPECT_TRUE(framesOfChunk({1, 2}, {2, 5}).empty());
}

// --- the Slurm array environment ------------------------------------------------------------------

TEST(SlurmChunk, NoneOutsideAnArrayTask) {
  std::string error;
  EXPECT_FALSE(chunkFromSlurm(fakeEnvironment({{"SLURM_JOB_ID", "12"}}), &error));
  EXPECT_EQ(error, "");
}

TEST(SlurmChunk, FromTaskIdAndCountOrRange) {
  std::string error;
  auto chunk = chunkFromSlurm(fakeEnvironment({{"SLURM_ARRAY_TASK_ID", "3"}, {"SLURM_ARRAY_TASK_MIN", "1"}, {"SLURM_ARRAY_TASK_MAX", "4"},
                                               {"SLURM_ARRAY_TASK_COUNT", "4"}, {"SLURM_ARRAY_TASK_STEP", "1"}}),
                              &error);
  ASSERT_TRUE(chunk) << error;
  EXPECT_EQ(chunk->index, 3);
  EXPECT_EQ(chunk->count, 4);
  // An array from 0 (--array=0-9): task 0 is chunk 1.
  chunk = chunkFromSlurm(fakeEnvironment({{"SLURM_ARRAY_TASK_ID", "0"}, {"SLURM_ARRAY_TASK_MIN", "0"}, {"SLURM_ARRAY_TASK_MAX", "9"}}), &error);
  ASSERT_TRUE(chunk) << error;
  EXPECT_EQ(chunk->index, 1);
  EXPECT_EQ(chunk->count, 10);
  // COUNT alone, MIN taken as 1.
  chunk = chunkFromSlurm(fakeEnvironment({{"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_COUNT", "5"}}), &error);
  ASSERT_TRUE(chunk) << error;
  EXPECT_EQ(chunk->index, 2);
  EXPECT_EQ(chunk->count, 5);
  // A stepped array (--array=1-7:2 is tasks 1, 3, 5, 7): task 5 is chunk 3 of 4.
  chunk = chunkFromSlurm(fakeEnvironment({{"SLURM_ARRAY_TASK_ID", "5"}, {"SLURM_ARRAY_TASK_MIN", "1"}, {"SLURM_ARRAY_TASK_MAX", "7"},
                                          {"SLURM_ARRAY_TASK_STEP", "2"}, {"SLURM_ARRAY_TASK_COUNT", "4"}}),
                         &error);
  ASSERT_TRUE(chunk) << error;
  EXPECT_EQ(chunk->index, 3);
  EXPECT_EQ(chunk->count, 4);
}

TEST(SlurmChunk, MalformedOrIrregularArraysAreErrors) {
  const std::vector<std::map<std::string, std::string>> bad = {
      {{"SLURM_ARRAY_TASK_ID", "x"}, {"SLURM_ARRAY_TASK_COUNT", "4"}},
      {{"SLURM_ARRAY_TASK_ID", ""}, {"SLURM_ARRAY_TASK_COUNT", "4"}},
      {{"SLURM_ARRAY_TASK_ID", "-1"}, {"SLURM_ARRAY_TASK_COUNT", "4"}},
      {{"SLURM_ARRAY_TASK_ID", "2"}},                                                  // no size
      {{"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_COUNT", "zero"}},
      {{"SLURM_ARRAY_TASK_ID", "9"}, {"SLURM_ARRAY_TASK_MIN", "1"}, {"SLURM_ARRAY_TASK_MAX", "9"}, {"SLURM_ARRAY_TASK_COUNT", "3"}},  // 1,4,9
      {{"SLURM_ARRAY_TASK_ID", "5"}, {"SLURM_ARRAY_TASK_COUNT", "4"}},                 // beyond the array
      {{"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_MIN", "3"}, {"SLURM_ARRAY_TASK_MAX", "6"}},  // below MIN
      {{"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_MIN", "1"}, {"SLURM_ARRAY_TASK_MAX", "7"}, {"SLURM_ARRAY_TASK_STEP", "2"}},  // off step
      {{"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_MIN", "1"}, {"SLURM_ARRAY_TASK_MAX", "7"}, {"SLURM_ARRAY_TASK_STEP", "0"}},
      {{"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_MIN", "5"}, {"SLURM_ARRAY_TASK_MAX", "1"}},  // MAX < MIN
  };
  for (const auto& values : bad) {
    std::string error;
    EXPECT_FALSE(chunkFromSlurm(fakeEnvironment(values), &error)) << values.at("SLURM_ARRAY_TASK_ID");
    EXPECT_NE(error.find("pass --chunk"), std::string::npos) << error;
  }
}

// --- the record -----------------------------------------------------------------------------------

TEST(Record, DigestIsTheSha256OfTheFileBytes) {
  TempDir dir;
  const FileDigest abc = digestFile(dir.write("abc", "abc").string());
  EXPECT_EQ(abc.sha256, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(abc.bytes, 3u);
  const FileDigest empty = digestFile(dir.write("empty", "").string());
  EXPECT_EQ(empty.sha256, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // More than one read block.
  const FileDigest big = digestFile(dir.write("big", std::string(3 << 20, 'a')).string());
  EXPECT_EQ(big.bytes, 3u << 20);
  EXPECT_EQ(big.sha256.size(), 64u);
  EXPECT_THROW(digestFile((dir.path() / "missing").string()), std::runtime_error);
  EXPECT_THROW(digestFile(dir.path().string()), std::runtime_error);  // a directory
}

TEST(Record, LineHoldsEveryFieldAsJson) {
  TempDir dir;
  RecordLog log((dir.path() / "sub" / "r.jsonl").string(),
                fakeEnvironment({{"SLURM_ARRAY_JOB_ID", "4711"}, {"SLURM_JOB_ID", "4714"}, {"SLURM_ARRAY_TASK_ID", "3"}}), Chunk{3, 4});
  FrameRecord record{12, "rendered", {{"out/f \"0012\".exr", 1234, "ab12"}}, 1.23456, ""};
  const nlohmann::json json = nlohmann::json::parse(log.line(record));
  EXPECT_EQ(json["frame"], 12);
  EXPECT_EQ(json["status"], "rendered");
  ASSERT_EQ(json["files"].size(), 1u);
  EXPECT_EQ(json["files"][0]["path"], "out/f \"0012\".exr");
  EXPECT_EQ(json["files"][0]["bytes"], 1234);
  EXPECT_EQ(json["files"][0]["sha256"], "ab12");
  EXPECT_DOUBLE_EQ(json["seconds"].get<double>(), 1.235);
  EXPECT_EQ(json["job"], "4711");  // the array's id, not the task's own job id
  EXPECT_EQ(json["task"], "3");
  EXPECT_EQ(json["chunk"], "3/4");
  EXPECT_EQ(json["error"], "");
  EXPECT_FALSE(json["host"].get<std::string>().empty());
  const std::string finished = json["finished"];
  EXPECT_EQ(finished.size(), 20u) << finished;  // 2026-12-14T13:02:11Z
  EXPECT_EQ(finished.back(), 'Z');
  // Bytes that are not UTF-8 do not break the line.
  FrameRecord odd{1, "failed", {}, 0, std::string("bad \xff byte")};
  EXPECT_NO_THROW(nlohmann::json::parse(log.line(odd)));
}

TEST(Record, ManyProcessesAppendWholeLines) {
  TempDir dir;
  const fs::path path = dir.path() / "r.jsonl";
  constexpr int kProcesses = 6, kLines = 300;
  std::vector<pid_t> children;
  for (int p = 0; p < kProcesses; ++p) {
    const pid_t pid = fork();
    if (pid == 0) {
      try {
        RecordLog log(path.string(), fakeEnvironment({{"SLURM_ARRAY_TASK_ID", std::to_string(p + 1)}}), std::nullopt);
        // Long lines (many files with long names), so a torn or interleaved write would show.
        FrameRecord record{0, "rendered", {}, 0.5, ""};
        for (int f = 0; f < 20; ++f) record.files.push_back({std::string(200, static_cast<char>('a' + p)) + std::to_string(f), 1, "00"});
        for (int i = 0; i < kLines; ++i) {
          record.frame = p * kLines + i;
          log.append(record);
        }
      } catch (...) {
        _exit(1);
      }
      _exit(0);
    }
    children.push_back(pid);
  }
  for (pid_t child : children) {
    int status = 0;
    waitpid(child, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  std::set<int> frames;
  for (const nlohmann::json& line : readRecord(path)) {
    frames.insert(line["frame"].get<int>());
    const int p = line["frame"].get<int>() / kLines;
    EXPECT_EQ(line["task"], std::to_string(p + 1));
    for (const auto& file : line["files"]) EXPECT_EQ(file["path"].get<std::string>()[0], static_cast<char>('a' + p));
  }
  EXPECT_EQ(frames.size(), static_cast<std::size_t>(kProcesses * kLines));
}

TEST(Record, AWriteThatFailsPartWayLeavesNoHalfLine) {
  TempDir dir;
  const fs::path path = dir.path() / "r.jsonl";
  {
    RecordLog log(path.string(), fakeEnvironment({}), std::nullopt);
    log.append({1, "rendered", {}, 0.5, ""});
  }
  const std::uintmax_t before = fs::file_size(path);
  // A child whose files may grow only 40 bytes past the record's end: a long line gets partly
  // written, then write(2) fails (EFBIG), as on a full disk.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{static_cast<rlim_t>(before + 40), static_cast<rlim_t>(before + 40)};
    setrlimit(RLIMIT_FSIZE, &limit);
    try {
      RecordLog log(path.string(), fakeEnvironment({}), std::nullopt);
      log.append({2, "failed", {}, 0, std::string(500, 'x')});
    } catch (const std::runtime_error& e) {
      _exit(std::string(e.what()).find("cannot append to the record") != std::string::npos ? 0 : 2);
    }
    _exit(1);  // no error reported
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the failed write was not reported; 2: wrong message";
  EXPECT_EQ(fs::file_size(path), before);  // cut back: still whole lines only
  EXPECT_EQ(readRecord(path).size(), 1u);
}

TEST(Record, AnUnopenableRecordIsAnError) {
  TempDir dir;
  dir.write("file", "x");
  EXPECT_THROW(RecordLog((dir.path() / "file" / "r.jsonl").string(), fakeEnvironment({}), std::nullopt), std::runtime_error);
  EXPECT_THROW(RecordLog(dir.path().string(), fakeEnvironment({}), std::nullopt), std::runtime_error);  // a directory
}

// --- render --chunk / --record ------------------------------------------------------------------

TEST(FarmRender, AChunkRendersOnlyItsSliceAndRecordsIt) {
  TempDir dir;
  RenderOptions options;
  options.script = dir.write("shot.hf", kSmallScene).string();
  options.frames = "1-8";
  options.output = (dir.path() / "out" / "f.####").string();
  options.chunk = "2/3";
  options.record = (dir.path() / "record.jsonl").string();
  Captured result = render(options);
  ASSERT_EQ(result.status, kExitOk) << result.err;
  EXPECT_NE(result.err.find("chunk 2/3: frames 3 to 5, 3 of 8"), std::string::npos) << result.err;
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir.path() / "out")) names.insert(entry.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"f.0003.exr", "f.0003.png", "f.0004.exr", "f.0004.png", "f.0005.exr", "f.0005.png"}));
  const std::vector<nlohmann::json> lines = readRecord(options.record);
  ASSERT_EQ(lines.size(), 3u);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i]["frame"], static_cast<int>(3 + i));
    EXPECT_EQ(lines[i]["status"], "rendered");
    EXPECT_EQ(lines[i]["chunk"], "2/3");
    ASSERT_EQ(lines[i]["files"].size(), 2u);
    for (const auto& file : lines[i]["files"]) {
      const FileDigest actual = digestFile(file["path"]);
      EXPECT_EQ(file["sha256"], actual.sha256);
      EXPECT_EQ(file["bytes"], actual.bytes);
    }
  }

  // Rerun with --skip-existing over the whole shot: the chunk's frames are skipped (with their
  // digests), the others rendered.
  options.chunk.clear();
  options.skipExisting = true;
  result = render(options);
  ASSERT_EQ(result.status, kExitOk) << result.err;
  const std::vector<nlohmann::json> all = readRecord(options.record);
  ASSERT_EQ(all.size(), 3u + 8u);
  std::map<int, std::string> statusOf;
  for (std::size_t i = 3; i < all.size(); ++i) statusOf[all[i]["frame"].get<int>()] = all[i]["status"];
  EXPECT_EQ(statusOf, (std::map<int, std::string>{{1, "rendered"}, {2, "rendered"}, {3, "skipped"}, {4, "skipped"},
                                                 {5, "skipped"}, {6, "rendered"}, {7, "rendered"}, {8, "rendered"}}));
  // A skipped frame's files are listed with their sizes, not read again to be hashed.
  const nlohmann::json& skippedFrame3 = all[3 + 2];
  ASSERT_EQ(skippedFrame3["frame"], 3);
  ASSERT_EQ(skippedFrame3["files"].size(), 2u);
  EXPECT_EQ(skippedFrame3["files"][0]["path"], lines[0]["files"][0]["path"]);
  EXPECT_EQ(skippedFrame3["files"][0]["bytes"], lines[0]["files"][0]["bytes"]);
  EXPECT_EQ(skippedFrame3["files"][0]["sha256"], "");
}

TEST(FarmRender, AnEmptyChunkRendersNothingAndSucceeds) {
  TempDir dir;
  RenderOptions options;
  options.script = dir.write("shot.hf", kSmallScene).string();
  options.frames = "1-3";
  options.output = (dir.path() / "out" / "f.####").string();
  options.chunk = "5/9";
  Captured result = render(options);
  EXPECT_EQ(result.status, kExitOk) << result.err;
  EXPECT_NE(result.err.find("chunk 5/9: no frames (the shot has 3)"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
}

TEST(FarmRender, TheChunkComesFromTheSlurmArrayTask) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kSmallScene);
  std::string out;
  const std::vector<std::string> args = {"render", script.string(), "--frames", "1-8", "-o", (dir.path() / "f.####").string(), "--format", "png"};
  ASSERT_EQ(runCli(args, &out, {.environment = {"SLURM_ARRAY_TASK_ID=4", "SLURM_ARRAY_TASK_MIN=1", "SLURM_ARRAY_TASK_MAX=4", "SLURM_ARRAY_TASK_COUNT=4"}}), 0) << out;
  EXPECT_NE(out.find("chunk 4/4 (from the Slurm array task): frames 7 to 8, 2 of 8"), std::string::npos) << out;
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir.path()))
    if (entry.path().extension() == ".png") names.insert(entry.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"f.0007.png", "f.0008.png"}));
  // --chunk wins over the environment.
  ASSERT_EQ(runCli({"render", script.string(), "--frames", "1-8", "-o", (dir.path() / "g.####").string(), "--format", "png", "--chunk", "1/4"}, &out,
                   {.environment = {"SLURM_ARRAY_TASK_ID=4", "SLURM_ARRAY_TASK_COUNT=4"}}),
            0)
      << out;
  EXPECT_TRUE(fs::exists(dir.path() / "g.0001.png"));
  EXPECT_FALSE(fs::exists(dir.path() / "g.0007.png"));
  // A malformed array environment is a usage error, before anything renders.
  EXPECT_EQ(runCli(args, &out, {.environment = {"SLURM_ARRAY_TASK_ID=oops", "SLURM_ARRAY_TASK_COUNT=4"}}), kExitUsage);
  EXPECT_NE(out.find("SLURM_ARRAY_TASK_ID is 'oops'"), std::string::npos) << out;
  EXPECT_EQ(runCli({"render", script.string(), "--chunk", "9/4"}, &out), kExitUsage);
  EXPECT_NE(out.find("--chunk must be i/n"), std::string::npos) << out;
}

TEST(FarmRender, AFailedFrameDoesNotStopTheChunkButFailsTheExitStatus) {
  TempDir dir;
  RenderOptions options;
  options.script = dir.write("shot.hf", kSmallScene).string();
  options.frames = "1-3";
  options.formats = "exr";
  options.output = (dir.path() / "f.####").string();
  options.record = (dir.path() / "record.jsonl").string();
  fs::create_directories(dir.path() / "f.0002.exr" / "in-the-way");  // frame 2 cannot be moved into place
  for (int threads : {1, 2}) {
    options.threads = threads;
    fs::remove(dir.path() / "f.0001.exr");
    fs::remove(dir.path() / "f.0003.exr");
    fs::remove(options.record);
    Captured result = render(options);
    EXPECT_EQ(result.status, kExitFailure) << result.err;
    EXPECT_NE(result.err.find("handfactory: error: frame 2: "), std::string::npos) << result.err;
    EXPECT_NE(result.err.find("1 of 3 frames failed"), std::string::npos) << result.err;
    EXPECT_TRUE(fs::is_regular_file(dir.path() / "f.0001.exr")) << threads;
    EXPECT_TRUE(fs::is_regular_file(dir.path() / "f.0003.exr")) << threads;
    const std::vector<nlohmann::json> lines = readRecord(options.record);
    ASSERT_EQ(lines.size(), 3u);
    EXPECT_EQ(lines[1]["frame"], 2);
    EXPECT_EQ(lines[1]["status"], "failed");
    EXPECT_NE(lines[1]["error"].get<std::string>().find("f.0002.exr"), std::string::npos) << lines[1];
    EXPECT_TRUE(lines[1]["files"].empty());
    EXPECT_EQ(lines[2]["status"], "rendered");
  }
}

TEST(FarmRender, AnUnwritableRecordFailsBeforeRendering) {
  TempDir dir;
  dir.write("file", "x");
  RenderOptions options;
  options.script = dir.write("shot.hf", kSmallScene).string();
  options.frames = "1";
  options.output = (dir.path() / "f.####").string();
  options.record = (dir.path() / "file" / "r.jsonl").string();
  Captured result = render(options);
  EXPECT_EQ(result.status, kExitFailure);
  EXPECT_NE(result.err.find("cannot create the directory of the record"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(dir.path() / "f.0001.exr"));
}

// --- farm submit ------------------------------------------------------------------------------------

TEST(FarmSubmit, TheSbatchCommandCarriesTheArrayTheProgramAndTheRenderOptions) {
  FarmSubmitOptions options;
  options.script = "shots/grasp.hf";
  options.tasks = 16;
  options.partition = "render";
  options.wait = true;
  options.self = "/opt/hf/bin/handfactory";
  options.record = "/shared/grasp/frames.jsonl";
  options.renderArgs = {"--frames", "1-240", "-o", "/shared/grasp/f.####"};
  const std::vector<std::string> command = sbatchCommand(options, "/opt/hf/share/handfactory/farm/slurm/render.sbatch");
  // No --export: HANDFACTORY travels in sbatch's own environment (see runFarmSubmit).
  EXPECT_EQ(command, (std::vector<std::string>{"sbatch", "--array=1-16", "--job-name=handfactory-grasp", "--partition=render", "--wait",
                                               "/opt/hf/share/handfactory/farm/slurm/render.sbatch", "shots/grasp.hf", "--frames", "1-240",
                                               "-o", "/shared/grasp/f.####", "--record", "/shared/grasp/frames.jsonl"}));
}

TEST(FarmSubmit, ShellQuoting) {
  EXPECT_EQ(shellQuote("f.####"), "f.####");
  EXPECT_EQ(shellQuote("--array=1-4"), "--array=1-4");
  EXPECT_EQ(shellQuote("my dir/f"), "'my dir/f'");
  EXPECT_EQ(shellQuote("it's"), "'it'\\''s'");
  EXPECT_EQ(shellQuote(""), "''");
  EXPECT_EQ(shellQuote("$HOME"), "'$HOME'");
}

TEST(FarmSubmit, DryRunPrintsTheCommandAndRunsNothing) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kSmallScene);
  std::string out;
  ASSERT_EQ(runCli({"farm", "submit", script.string(), "--tasks", "4", "--partition", "gpu", "--dry-run", "--", "--frames", "1-8", "-o",
                    (dir.path() / "my frames" / "f.####").string()},
                   &out, {.environment = {"PATH=/nonexistent"}}),
            0)
      << out;
  EXPECT_NE(out.find("HANDFACTORY=" HF_CLI_PATH " sbatch --array=1-4 --job-name=handfactory-shot --partition=gpu "), std::string::npos) << out;
  EXPECT_NE(out.find("farm/slurm/render.sbatch " + script.string() + " --frames 1-8 -o '"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir.path() / "my frames"));
}

TEST(FarmSubmit, BadInputIsRefusedBeforeSbatchRuns) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kSmallScene);
  const fs::path broken = dir.write("broken.hf", "RESOLUTION 32 24\nOBJECT ball SPHERE oops\n");
  std::string out;
  // The script's errors, located.
  EXPECT_EQ(runCli({"farm", "submit", broken.string(), "--tasks", "2", "--dry-run"}, &out), kExitFailure);
  EXPECT_NE(out.find("broken.hf:2:"), std::string::npos) << out;
  EXPECT_EQ(out.find("sbatch --array"), std::string::npos) << out;
  // --chunk is the array's business.
  EXPECT_EQ(runCli({"farm", "submit", script.string(), "--tasks", "2", "--dry-run", "--", "--chunk", "1/2"}, &out), kExitUsage);
  EXPECT_NE(out.find("do not pass --chunk"), std::string::npos) << out;
  // Options that need values, or a count of tasks out of range.
  EXPECT_EQ(runCli({"farm", "submit", script.string(), "--dry-run"}, &out), kExitUsage);
  EXPECT_EQ(runCli({"farm", "submit", script.string(), "--tasks", "0", "--dry-run"}, &out), kExitUsage);
  EXPECT_EQ(runCli({"farm", "submit", script.string(), "--tasks", "two", "--dry-run"}, &out), kExitUsage);
  EXPECT_EQ(runCli({"farm"}, &out), kExitUsage);
  // Render options must come after "--".
  EXPECT_EQ(runCli({"farm", "submit", script.string(), "--tasks", "2", "--frames", "1-8", "--dry-run"}, &out), kExitUsage);
  // A job script that is not there.
  EXPECT_EQ(runCli({"farm", "submit", script.string(), "--tasks", "2", "--sbatch-script", (dir.path() / "none.sbatch").string()}, &out),
            kExitFailure);
  EXPECT_NE(out.find("no job script at"), std::string::npos) << out;
  // No sbatch on this host.
  EXPECT_EQ(runCli({"farm", "submit", script.string(), "--tasks", "2"}, &out, {.environment = {"PATH=/nonexistent"}}), kExitFailure);
  EXPECT_NE(out.find("cannot run sbatch"), std::string::npos) << out;
}

// A stand-in sbatch: records its arguments and HANDFACTORY, runs the job script's render itself
// (as one task of --tasks 1 would) when `render` is set, and exits with `status`.
fs::path fakeSbatch(const TempDir& dir, int status, bool render) {
  const fs::path bin = dir.path() / "bin";
  fs::create_directories(bin);
  std::ofstream script(bin / "sbatch");
  script << "#!/bin/sh\n"
         << "printf '%s\\n' \"$@\" > \"" << (dir.path() / "args").string() << "\"\n"
         << "printf '%s\\n' \"$HANDFACTORY\" > \"" << (dir.path() / "env").string() << "\"\n";
  if (render) script << "while [ \"${1#--}\" != \"$1\" ]; do shift; done\nshift\n\"$HANDFACTORY\" render \"$@\" -q\n";
  script << "exit " << status << "\n";
  script.close();
  fs::permissions(bin / "sbatch", fs::perms::owner_all);
  return bin;
}

std::vector<std::string> linesOf(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(FarmSubmit, ExitsWithSbatchsStatusAndGivesTheJobItsOwnProgram) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kSmallScene);
  const fs::path bin = fakeSbatch(dir, 3, false);  // as sbatch --wait does for a failed task
  std::string out;
  EXPECT_EQ(runCli({"farm", "submit", script.string(), "--tasks", "3", "--wait"}, &out, {.environment = {"PATH=" + bin.string() + ":/usr/bin:/bin"}}), 3) << out;
  const std::vector<std::string> args = linesOf(dir.path() / "args");
  ASSERT_GE(args.size(), 5u);
  EXPECT_EQ(args[0], "--array=1-3");
  EXPECT_NE(std::find(args.begin(), args.end(), "--wait"), args.end());
  EXPECT_TRUE(std::none_of(args.begin(), args.end(), [](const std::string& a) { return a.rfind("--export", 0) == 0; }));
  EXPECT_EQ(args.back(), script.string());
  EXPECT_EQ(linesOf(dir.path() / "env"), std::vector<std::string>{HF_CLI_PATH});
}

TEST(FarmSubmit, WaitChecksTheFramesOnDiskAfterSbatchSucceeds) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kSmallScene);
  const std::string out0 = (dir.path() / "out" / "f.####").string();
  std::string out;
  // sbatch says 0 but nothing was rendered (a purged failure): farm submit --wait says 1.
  fs::path bin = fakeSbatch(dir, 0, false);
  EXPECT_EQ(runCli({"farm", "submit", script.string(), "--tasks", "2", "--wait", "--", "--frames", "1-4", "-o", out0, "--format", "png"}, &out,
                   {.environment = {"PATH=" + bin.string() + ":/usr/bin:/bin"}}),
            kExitFailure)
      << out;
  EXPECT_NE(out.find("missing 4 of 4 frames: 1-4"), std::string::npos) << out;
  EXPECT_NE(out.find("the array has ended but frames are missing"), std::string::npos) << out;
  // A stand-in that really renders the frames: 0.
  bin = fakeSbatch(dir, 0, true);
  EXPECT_EQ(runCli({"farm", "submit", script.string(), "--tasks", "1", "--wait", "--", "--frames", "1-4", "-o", out0, "--format", "png"}, &out,
                   {.environment = {"PATH=" + bin.string() + ":/usr/bin:/bin"}}),
            kExitOk)
      << out;
  EXPECT_NE(out.find("all 4 frames are on disk"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "f.0004.png"));
}

TEST(FarmRender, ListMissingRendersNothingAndNamesTheMissingFrames) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kSmallScene);
  const std::string pattern = (dir.path() / "f.####").string();
  std::string out;
  // Whole frames (a file that is not a whole image does not count: see output_files_test).
  ASSERT_EQ(runCli({"render", script.string(), "--frames", "2", "-o", pattern, "-q"}, &out), kExitOk) << out;
  ASSERT_EQ(runCli({"render", script.string(), "--frames", "3", "-o", pattern + ".png", "-q"}, &out), kExitOk) << out;  // its EXR is missing
  EXPECT_EQ(runCli({"render", script.string(), "--frames", "1-6", "-o", pattern, "--list-missing"}, &out), kExitFailure) << out;
  EXPECT_NE(out.find("missing 5 of 6 frames: 1,3-6"), std::string::npos) << out;
  EXPECT_EQ(runCli({"render", script.string(), "--frames", "1-6", "-o", pattern, "--list-missing", "--chunk", "1/3"}, &out), kExitFailure) << out;
  EXPECT_NE(out.find("missing 1 of 2 frames: 1"), std::string::npos) << out;
  EXPECT_EQ(runCli({"render", script.string(), "--frames", "2", "-o", pattern, "--list-missing"}, &out), kExitOk) << out;
  EXPECT_NE(out.find("all 1 frames are on disk"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir.path() / "f.0001.exr"));
}

TEST(FrameListFormat, RunsBecomeRangesAndReadBack) {
  EXPECT_EQ(formatFrameList({}), "");
  EXPECT_EQ(formatFrameList({7}), "7");
  EXPECT_EQ(formatFrameList({1, 2, 3, 5, 8, 9}), "1-3,5,8-9");
  EXPECT_EQ(formatFrameList({-3, -2, 0}), "-3--2,0");
  std::string error;
  for (const std::vector<int>& frames : std::vector<std::vector<int>>{{1, 2, 3, 5, 8, 9}, {-3, -2, 0}, {4}, {1, 3, 5}})
    EXPECT_EQ(parseFrameList(formatFrameList(frames), &error), frames) << formatFrameList(frames);
}
