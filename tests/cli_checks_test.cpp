// The command line's checks (issue 19): `diff` refusing files that are not regular without opening
// them, output patterns without a file name, explicitly empty values, non-finite numbers,
// mistyped subcommands and -q.
#include "app/cli_checks.h"
#include "app/commands.h"
#include "app/output_pattern.h"
#include "image/compare.h"
#include "output_test_support.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::app;
using namespace hf::test;

// --- diff on files that are not regular ----------------------------------------------------------

TEST(DiffSafety, RefusesDevicesFifosAndDirectoriesWithoutOpeningThem) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kScene);
  ASSERT_EQ(run({.args = {"render", script.string(), "-q", "-o", (dir.path() / "a.####.exr").string(), "--frames", "1"}}), 0);
  const std::string image = (dir.path() / "a.0001.exr").string();
  const fs::path fifo = dir.path() / "fifo.exr";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  bool second = false;
  for (const std::string& bad : {std::string("/dev/zero"), std::string("/dev/urandom"), fifo.string(), dir.path().string()}) {
    std::string output;
    EXPECT_EQ(run({.args = second ? std::vector<std::string>{"diff", image, bad} : std::vector<std::string>{"diff", bad, image}}, &output, 10), 4)
        << bad << ": " << output;
    EXPECT_NE(output.find("not a regular file"), std::string::npos) << output;
    EXPECT_NE(output.find(bad), std::string::npos) << output;
    second = !second;
  }
  // In-process too: compareFiles and readFrame refuse them the same way.
  const hf::image::CompareResult result = hf::image::compareFiles(image, fifo, {});
  EXPECT_EQ(result.status, hf::image::CompareStatus::FileError);
  EXPECT_NE(result.message.find("not a regular file"), std::string::npos) << result.message;
  EXPECT_THROW(hf::image::readFrame("/dev/zero"), hf::image::ImageError);
  EXPECT_THROW(hf::image::readFrameHeader(fifo), hf::image::ImageError);
}

// --- the command line's checks -------------------------------------------------------------------

TEST(CliChecks, OutputPatternsWithoutAFileNameAreRefused) {
  for (const char* pattern : {"dir/", "/", "dir/.exr", "dir/.PNG", "dir/.", "dir/..", ".", "", "a/b/"})
    EXPECT_NE(outputPatternProblem(pattern).find("has no file name"), std::string::npos) << pattern;
  for (const char* pattern : {"f", "dir/f.####", "dir/.f.####.exr", "/x.png", "####", "dir/a.exr.png"})
    EXPECT_EQ(outputPatternProblem(pattern), "") << pattern;
  std::string error;
  EXPECT_FALSE(outputTargets("dir/.exr", "png", &error)) << "the name is still only an extension";
  EXPECT_NE(error.find("has no file name"), std::string::npos) << error;

  TempDir dir;
  const fs::path script = dir.write("shot.hf", kScene);
  const fs::path out = dir.path() / "out";
  fs::create_directories(out);
  for (const std::string& pattern : {out.string() + "/", std::string("/")}) {
    std::string output;
    EXPECT_EQ(run({.args = {"render", script.string(), "-o", pattern, "--frames", "1"}}, &output), kExitUsage) << pattern << ": " << output;
    EXPECT_NE(output.find("has no file name"), std::string::npos) << pattern << ": " << output;
  }
  EXPECT_TRUE(fs::is_empty(out)) << "nothing written, hidden or not";
  // The script's OUTPUT is held to the same rule, as an error at its line.
  const fs::path outputScript = dir.write("output.hf", std::string(kScene) + "OUTPUT \"" + out.string() + "/.exr\"\n");
  std::string output;
  EXPECT_EQ(run({.args = {"render", outputScript.string(), "--frames", "1"}}, &output), kExitFailure) << output;
  EXPECT_NE(output.find("output.hf:7:8: error: OUTPUT"), std::string::npos) << output;
  EXPECT_NE(output.find("has no file name"), std::string::npos) << output;
  EXPECT_TRUE(fs::is_empty(out));
}

TEST(CliChecks, ExplicitlyEmptyValuesAreUsageErrors) {
  // In-process, on a command line of the same shape.
  auto emptyIn = [](std::vector<std::string> words) {
    CLI::App app{"t"};
    CLI::App* render = app.add_subcommand("render");
    std::string script, output, frames, formats;
    bool quiet = false;
    render->add_option("script", script);
    render->add_option("-o,--output", output);
    render->add_option("--frames", frames);
    render->add_option("--format", formats);
    render->add_flag("-q", quiet);
    std::vector<char*> argv = {const_cast<char*>("t")};
    for (std::string& word : words) argv.push_back(word.data());
    app.parse(static_cast<int>(argv.size()), argv.data());
    return cli::emptyValue(app, "t");
  };
  EXPECT_EQ(emptyIn({"render", "s.hf", "-o", "f.####", "--frames", "1", "-q"}), std::nullopt);
  EXPECT_EQ(emptyIn({"render", "s.hf"}), std::nullopt);
  for (const std::vector<std::string>& words : {std::vector<std::string>{"render", "s.hf", "-o", ""}, std::vector<std::string>{"render", "s.hf", "--frames", ""},
                                                std::vector<std::string>{"render", "s.hf", "--format", ""}, std::vector<std::string>{"render", ""}}) {
    const std::optional<std::string> found = emptyIn(words);
    ASSERT_TRUE(found) << words[2 % words.size()];
    EXPECT_NE(found->find("an empty value"), std::string::npos) << *found;
  }

  // The real command line: -o '', --frames '', --format '' and an empty file name.
  TempDir dir;
  const fs::path script = dir.write("shot.hf", kScene);
  const fs::path out = dir.path() / "out";
  const std::string pattern = (out / "f.####").string();
  const std::vector<std::vector<std::string>> cases = {
      {"render", script.string(), "-o", "", "--frames", "1"},
      {"render", script.string(), "-o", pattern, "--frames", ""},
      {"render", script.string(), "-o", pattern, "--frames", "1", "--format", ""},
      {"diff", "", ""},
  };
  for (const std::vector<std::string>& args : cases) {
    std::string output, shown;
    for (const std::string& word : args) shown += "'" + word + "' ";
    EXPECT_EQ(run({.args = args}, &output), kExitUsage) << shown << output;
    EXPECT_NE(output.find("an empty value"), std::string::npos) << shown << output;
  }
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliChecks, EveryFloatingPointOptionRefusesNanAndInfinity) {
  // The check itself, for float and double options.
  auto refuses = [](const CLI::Validator& check, std::string text) { return !check(text).empty(); };
  const CLI::Validator forFloat = cli::finiteNumber<float>(), forDouble = cli::finiteNumber<double>();
  for (const char* bad : {"nan", "NaN", "-nan", "nan(0x1)", "inf", "-inf", "INF", "infinity", "-Infinity", "1e999", "-1e400"}) {
    EXPECT_TRUE(refuses(forFloat, bad)) << bad;
    EXPECT_TRUE(refuses(forDouble, bad)) << bad;
  }
  EXPECT_TRUE(refuses(forFloat, "1e39")) << "beyond a float: infinity once converted";
  EXPECT_FALSE(refuses(forDouble, "1e39"));
  for (const char* good : {"0", "1e-6", "20", "-3.5", "3.4e38", "0x1p-3"}) {
    EXPECT_FALSE(refuses(forFloat, good)) << good;
    EXPECT_FALSE(refuses(forDouble, good)) << good;
  }
  EXPECT_FALSE(refuses(forFloat, "lots")) << "not a number: CLI11's conversion refuses it";

  // Every floating-point option of every subcommand uses it.
  const std::vector<std::pair<std::vector<std::string>, std::string>> options = {
      {{"diff", "a.exr", "b.exr", "--fail"}, "nan"},         {{"diff", "a.exr", "b.exr", "--failpercent"}, "nan"},
      {{"diff", "a.exr", "b.exr", "--hardfail"}, "inf"},     {{"diff", "a.exr", "b.exr", "--warn"}, "-nan"},
      {{"diff", "a.exr", "b.exr", "--warnpercent"}, "NaN"},  {{"diff", "a.exr", "b.exr", "--scale"}, "1e999"},
      {{"check", "x.hf", "--contacts", "--max-depth"}, "nan"}, {{"landmarks", "--detail"}, "nan"},
  };
  std::string output;
  for (const auto& [command, value] : options) {
    std::vector<std::string> args = command;
    args.push_back(value);
    EXPECT_EQ(run({.args = args}, &output), kExitUsage) << args[args.size() - 2] << " " << value << ": " << output;
    EXPECT_NE(output.find("must be a finite number"), std::string::npos) << args[args.size() - 2] << " " << value << ": " << output;
  }
}

TEST(CliChecks, MistypedSubcommandsGetADidYouMean) {
  std::string output;
  EXPECT_EQ(run({.args = {"rendr", "x.hf"}}, &output), kExitUsage);
  EXPECT_NE(output.find("unknown command 'rendr'; did you mean 'render'?"), std::string::npos) << output;
  EXPECT_EQ(run({.args = {"farm", "submt", "x.hf"}}, &output), kExitUsage);
  EXPECT_NE(output.find("unknown command 'farm submt'; did you mean 'farm submit'?"), std::string::npos) << output;
  EXPECT_EQ(run({.args = {"paint"}}, &output), kExitUsage);
  EXPECT_NE(output.find("unknown command 'paint'"), std::string::npos) << output;
  EXPECT_EQ(output.find("did you mean"), std::string::npos) << output;
  // A control character in the word is not echoed raw.
  EXPECT_EQ(run({.args = {"ren\x1b]0;pwned\x07"}}, &output), kExitUsage);
  EXPECT_EQ(output.find('\x1b'), std::string::npos) << output;
  EXPECT_EQ(output.find('\x07'), std::string::npos) << output;
  EXPECT_NE(output.find("\\x1b"), std::string::npos) << output;
}

TEST(CliChecks, QuietPrintsErrorsOnly) {
  TempDir dir;
  // One key for the camera's eye: a warning for each of its coordinates.
  const fs::path script = dir.write("warn.hf", std::string(kScene) + "CAMERA LOOKAT 1 1 1 0 1 0\n");
  const fs::path out = dir.path() / "out";
  std::string loud, quiet;
  ASSERT_EQ(run({.args = {"render", script.string(), "-o", (out / "f.####").string(), "--frames", "1"}}, &loud), 0) << loud;
  ASSERT_NE(loud.find("warning:"), std::string::npos) << "the script must warn for this test to mean anything: " << loud;
  ASSERT_EQ(run({.args = {"render", script.string(), "-q", "-o", (out / "g.####").string(), "--frames", "1"}}, &quiet), 0) << quiet;
  EXPECT_EQ(quiet, "");
  // Errors still come through, with the notes that belong to them.
  const fs::path broken = dir.write("broken.hf", std::string(kScene) + "CAMERA LOOKAT 1 1 1 0 1 0\nOBJECT ball SPHERE oops\n");
  EXPECT_EQ(run({.args = {"render", broken.string(), "-q", "-o", (out / "h.####").string(), "--frames", "1"}}, &quiet), kExitFailure);
  EXPECT_NE(quiet.find("error:"), std::string::npos) << quiet;
  EXPECT_EQ(quiet.find("warning:"), std::string::npos) << quiet;
  // A chunk line and skipped frames are not errors either.
  EXPECT_EQ(run({.args = {"render", script.string(), "-q", "-o", (out / "f.####").string(), "--frames", "1", "--chunk", "1/1", "--skip-existing"}},
                &quiet),
            0);
  EXPECT_EQ(quiet, "");
}
