// movie and contact-sheet (issue 24, playback): synthetic PNG sequences written here with
// OpenImageIO, and a tiny rendered shot for the EXR path and the script's FPS. The MP4s are read
// back with Debian's ffprobe and decoded with ffmpeg, as a player would.
#include "app/commands.h"
#include "app/frame_sequence.h"
#include "cli_test_support.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::app;
using hf::test::listFiles;
using hf::test::runCli;
using hf::test::TempDir;

namespace {

using Rgb = std::array<int, 3>;

Rgb frameColour(int frame) { return {40 + 37 * frame % 200, 200 - 23 * frame % 150, 90 + 51 * frame % 160}; }

// `count` PNGs dir/seq/f.0001.png ... of `width` x `height`: each a solid frameColour(frame) with a
// white square in its top right quarter (something for the encoder to keep).
void writeSequence(const fs::path& folder, int first, int count, int width, int height) {
  fs::create_directories(folder);
  for (int f = first; f < first + count; ++f) {
    OIIO::ImageBuf image(OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::UINT8));
    const Rgb c = frameColour(f);
    const float colour[3] = {c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f}, white[3] = {1, 1, 1};
    OIIO::ImageBufAlgo::fill(image, colour);
    OIIO::ImageBufAlgo::fill(image, white, OIIO::ROI(width * 3 / 4, width * 7 / 8, height / 8, height / 4, 0, 1, 0, 3));
    char name[32];
    std::snprintf(name, sizeof name, "f.%04d.png", f);
    ASSERT_TRUE(image.write((folder / name).string())) << image.geterror();
  }
}

// A command's standard output (stderr dropped).
std::string capture(const std::string& command) {
  std::string out;
  if (FILE* pipe = ::popen(command.c_str(), "r")) {
    char buffer[4096];
    std::size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
    ::pclose(pipe);
  }
  return out;
}

// ffprobe's view of the first video stream, counting the frames by decoding them.
std::map<std::string, std::string> probe(const fs::path& movie) {
  const std::string out = capture("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
                                  "stream=codec_name,pix_fmt,width,height,r_frame_rate,nb_read_frames -of default=noprint_wrappers=1 '" +
                                  movie.string() + "' 2>/dev/null");
  std::map<std::string, std::string> fields;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);)
    if (const std::size_t eq = line.find('='); eq != std::string::npos) fields[line.substr(0, eq)] = line.substr(eq + 1);
  return fields;
}

// Frame `index` of the movie decoded to RGB bytes.
std::vector<unsigned char> decodeFrame(const fs::path& movie, int index) {
  const std::string out = capture("ffmpeg -v error -i '" + movie.string() + "' -vf 'select=eq(n\\," + std::to_string(index) +
                                  ")' -frames:v 1 -f rawvideo -pix_fmt rgb24 - 2>/dev/null");
  return std::vector<unsigned char>(out.begin(), out.end());
}

// The MP4's top-level boxes in file order ("ftyp", "moov", "mdat", ...).
std::vector<std::string> topLevelBoxes(const fs::path& movie) {
  std::ifstream in(movie, std::ios::binary);
  std::vector<std::string> boxes;
  for (;;) {
    unsigned char header[8];
    if (!in.read(reinterpret_cast<char*>(header), 8)) break;
    unsigned long long size = (0ull + header[0]) << 24 | header[1] << 16 | header[2] << 8 | header[3];
    boxes.emplace_back(reinterpret_cast<char*>(header + 4), 4);
    if (size == 1) {
      unsigned char large[8];
      in.read(reinterpret_cast<char*>(large), 8);
      size = 0;
      for (unsigned char b : large) size = size << 8 | b;
      in.seekg(static_cast<std::streamoff>(size - 16), std::ios::cur);
    } else {
      if (size < 8) break;
      in.seekg(static_cast<std::streamoff>(size - 8), std::ios::cur);
    }
  }
  return boxes;
}

int run(const std::vector<std::string>& args, std::string* output) { return runCli(args, output); }

// The largest difference of any channel between two equal-sized RGB images inside a rectangle.
int maxDifference(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b, int width, int x0, int y0, int x1, int y1) {
  int largest = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x)
      for (int k = 0; k < 3; ++k) {
        const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3 + k;
        largest = std::max(largest, std::abs(int(a[i]) - int(b[i])));
      }
  return largest;
}

}  // namespace

TEST(Movie, EncodesH264Yuv420pWithTheFrameCountAndRateFastStart) {
  TempDir dir;
  writeSequence(dir.path() / "seq", 1, 7, 64, 48);
  std::string out;
  const fs::path movie = dir.path() / "out" / "seq.mp4";
  ASSERT_EQ(run({"movie", (dir.path() / "seq" / "f.####.png").string(), movie.string(), "--fps", "12"}, &out), 0) << out;
  EXPECT_NE(out.find("7 frames (1 to 7) of 64x48 at 12 fps (--fps)"), std::string::npos) << out;
  EXPECT_NE(out.find("frame 7:"), std::string::npos) << out;  // progress
  const auto fields = probe(movie);
  EXPECT_EQ(fields.at("codec_name"), "h264");
  EXPECT_EQ(fields.at("pix_fmt"), "yuv420p");
  EXPECT_EQ(fields.at("width"), "64");
  EXPECT_EQ(fields.at("height"), "48");
  EXPECT_EQ(fields.at("r_frame_rate"), "12/1");
  EXPECT_EQ(fields.at("nb_read_frames"), "7");
  // faststart: the index (moov) before the data, so that a browser plays while it downloads.
  const std::vector<std::string> boxes = topLevelBoxes(movie);
  const auto moov = std::find(boxes.begin(), boxes.end(), "moov"), mdat = std::find(boxes.begin(), boxes.end(), "mdat");
  ASSERT_NE(moov, boxes.end());
  ASSERT_NE(mdat, boxes.end());
  EXPECT_LT(moov, mdat);
  EXPECT_EQ(listFiles(dir.path() / "out"), std::vector<std::string>{"seq.mp4"});  // no temporary left
  // The colour survives (the frame's flat colour, within the encoder's loss).
  const std::vector<unsigned char> pixels = decodeFrame(movie, 2);
  ASSERT_EQ(pixels.size(), 64u * 48u * 3u);
  const Rgb expected = frameColour(3);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(pixels[(30 * 64 + 10) * 3 + k], expected[k], 4) << k;
}

TEST(Movie, FramesListAndNtscRate) {
  TempDir dir;
  writeSequence(dir.path() / "seq", 1, 6, 32, 32);
  std::string out;
  const fs::path movie = dir.path() / "two.mp4";
  ASSERT_EQ(run({"movie", (dir.path() / "seq" / "f.####.png").string(), movie.string(), "--frames", "2,4-5", "--fps", "29.97"}, &out), 0) << out;
  const auto fields = probe(movie);
  EXPECT_EQ(fields.at("nb_read_frames"), "3");
  EXPECT_EQ(fields.at("r_frame_rate"), "30000/1001");
  EXPECT_EQ(frameRateText(24), "24");
  EXPECT_EQ(frameRateText(23.976), "24000/1001");
  EXPECT_EQ(frameRateText(59.94), "60000/1001");
  EXPECT_EQ(frameRateText(12.5), "12500/1000");
}

TEST(Movie, OddSizesArePaddedToEven) {
  TempDir dir;
  writeSequence(dir.path() / "seq", 0, 3, 33, 17);
  std::string out;
  const fs::path movie = dir.path() / "odd.mp4";
  ASSERT_EQ(run({"movie", (dir.path() / "seq" / "f.####.png").string(), movie.string()}, &out), 0) << out;
  EXPECT_NE(out.find("33x17 padded to 34x18"), std::string::npos) << out;
  const auto fields = probe(movie);
  EXPECT_EQ(fields.at("width"), "34");
  EXPECT_EQ(fields.at("height"), "18");
  EXPECT_EQ(fields.at("nb_read_frames"), "3");
  EXPECT_EQ(fields.at("pix_fmt"), "yuv420p");
}

TEST(Movie, BurnInDrawsTheFrameNumberAtTheBottomLeft) {
  TempDir dir;
  writeSequence(dir.path() / "seq", 10, 3, 160, 96);
  const std::string pattern = (dir.path() / "seq" / "f.####.png").string();
  std::string out;
  ASSERT_EQ(run({"movie", pattern, (dir.path() / "plain.mp4").string(), "-q"}, &out), 0) << out;
  EXPECT_EQ(out, "");  // -q
  ASSERT_EQ(run({"movie", pattern, (dir.path() / "burnt.mp4").string(), "--burn-in"}, &out), 0) << out;
  for (int index = 0; index < 3; ++index) {
    const std::vector<unsigned char> plain = decodeFrame(dir.path() / "plain.mp4", index), burnt = decodeFrame(dir.path() / "burnt.mp4", index);
    ASSERT_EQ(plain.size(), 160u * 96u * 3u);
    ASSERT_EQ(burnt.size(), plain.size());
    // The number's box: the bottom left, about a sixteenth of the height high (font 10 px here).
    EXPECT_GT(maxDifference(plain, burnt, 160, 0, 96 - 24, 40, 96), 100) << index;
    // The rest of the picture (the top half) is as it was, within the encoder's loss.
    EXPECT_LE(maxDifference(plain, burnt, 160, 0, 0, 160, 40), 12) << index;
  }
  // The digits differ from frame to frame: frames 10 and 11 differ inside the box.
  const std::vector<unsigned char> a = decodeFrame(dir.path() / "burnt.mp4", 0), b = decodeFrame(dir.path() / "burnt.mp4", 1);
  ASSERT_EQ(a.size(), b.size());
  int changed = 0;
  for (int y = 96 - 24; y < 96; ++y)
    for (int x = 0; x < 40; ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * 160 + x) * 3;
      const bool textA = a[i] > 200 && a[i + 1] > 200 && a[i + 2] > 200, textB = b[i] > 200 && b[i + 1] > 200 && b[i + 2] > 200;
      changed += textA != textB;
    }
  EXPECT_GT(changed, 3);
}

TEST(Movie, TheScriptsFpsFromTheExrsAndExrFramesAsTheirPngs) {
  TempDir dir;
  const fs::path script = dir.write("shot.hf", std::string("FPS 12\n") + hf::test::kSmallScene);
  std::string out;
  ASSERT_EQ(run({"render", script.string(), "-o", (dir.path() / "r" / "s.####").string(), "--frames", "1-3", "-q"}, &out), 0) << out;
  ASSERT_EQ(run({"movie", (dir.path() / "r" / "s.####.png").string(), (dir.path() / "png.mp4").string()}, &out), 0) << out;
  EXPECT_NE(out.find("at 12 fps (the frames' script FPS)"), std::string::npos) << out;
  EXPECT_EQ(probe(dir.path() / "png.mp4").at("r_frame_rate"), "12/1");
  ASSERT_EQ(run({"movie", (dir.path() / "r" / "s.####.exr").string(), (dir.path() / "exr.mp4").string()}, &out), 0) << out;
  EXPECT_EQ(probe(dir.path() / "exr.mp4").at("r_frame_rate"), "12/1");
  EXPECT_EQ(probe(dir.path() / "exr.mp4").at("nb_read_frames"), "3");
  // An EXR reads as its review PNG shows it (BACKGROUND is black here), but for the EXR's half
  // colour: within one step of 255.
  for (int f = 1; f <= 3; ++f) {
    char exr[32], png[32];
    std::snprintf(exr, sizeof exr, "s.%04d.exr", f);
    std::snprintf(png, sizeof png, "s.%04d.png", f);
    const ReviewImage fromExr = readReviewImage(dir.path() / "r" / exr), fromPng = readReviewImage(dir.path() / "r" / png);
    EXPECT_EQ(fromExr.width, 48);
    EXPECT_EQ(fromExr.height, 32);
    ASSERT_EQ(fromExr.rgb.size(), fromPng.rgb.size());
    int largest = 0;
    std::size_t equal = 0;
    for (std::size_t i = 0; i < fromPng.rgb.size(); ++i) {
      largest = std::max(largest, std::abs(int(fromExr.rgb[i]) - int(fromPng.rgb[i])));
      equal += fromExr.rgb[i] == fromPng.rgb[i];
    }
    EXPECT_LE(largest, 1) << f;
    EXPECT_GT(equal, fromPng.rgb.size() * 9 / 10) << f;  // mostly the very bytes
    std::printf("frame %d: EXR against PNG: %zu of %zu bytes equal, largest difference %d\n", f, equal, fromPng.rgb.size(), largest);
  }
  // PNGs with no EXR beside them record no rate: 24, and it says so.
  writeSequence(dir.path() / "seq", 1, 2, 16, 16);
  ASSERT_EQ(run({"movie", (dir.path() / "seq" / "f.####.png").string(), (dir.path() / "d.mp4").string()}, &out), 0) << out;
  EXPECT_NE(out.find("at 24 fps (the default: the frames record no FPS)"), std::string::npos) << out;
  EXPECT_EQ(probe(dir.path() / "d.mp4").at("r_frame_rate"), "24/1");
}

TEST(Movie, BadInputsAreClearErrorsAndLeaveNoFile) {
  TempDir dir;
  writeSequence(dir.path() / "seq", 1, 4, 32, 24);
  const std::string pattern = (dir.path() / "seq" / "f.####.png").string();
  const fs::path movie = dir.path() / "out" / "m.mp4";
  std::string out;
  const auto nothingWritten = [&] { return listFiles(dir.path() / "out").empty(); };

  EXPECT_EQ(run({"movie", (dir.path() / "seq" / "g.####.png").string(), movie.string()}, &out), 1);
  EXPECT_NE(out.find("no file matches"), std::string::npos) << out;
  EXPECT_EQ(run({"movie", (dir.path() / "seq" / "f.png").string(), movie.string()}, &out), 1);
  EXPECT_NE(out.find("has no '#' run"), std::string::npos) << out;
  for (const char* fps : {"0", "-1", "abc", "nan", "inf"}) {
    EXPECT_EQ(run({"movie", pattern, movie.string(), "--fps", fps}, &out), 2) << fps;
    EXPECT_NE(out.find("--fps"), std::string::npos) << out;
  }
  EXPECT_EQ(run({"movie", pattern, movie.string(), "--frames", "3-x"}, &out), 2);
  EXPECT_NE(out.find("--frames"), std::string::npos) << out;
  EXPECT_EQ(run({"movie", pattern, movie.string(), "--frames", "2-6"}, &out), 1);
  EXPECT_NE(out.find("frame 5 is missing"), std::string::npos) << out;
  EXPECT_TRUE(nothingWritten());

  // Unwritable: the output's folder would be under a regular file; the output is a folder.
  const fs::path file = dir.write("plain.txt", "x");
  EXPECT_EQ(run({"movie", pattern, (file / "m.mp4").string()}, &out), 1);
  EXPECT_NE(out.find("cannot create the folder"), std::string::npos) << out;
  fs::create_directories(dir.path() / "out" / "folder.mp4");
  EXPECT_EQ(run({"movie", pattern, (dir.path() / "out" / "folder.mp4").string()}, &out), 1);
  EXPECT_NE(out.find("it is a folder"), std::string::npos) << out;
  fs::remove(dir.path() / "out" / "folder.mp4");

  // Without ffmpeg on PATH.
  {
    std::string noFfmpeg;
    hf::test::CliRun how;
    how.environment = {"PATH=/nonexistent"};
    EXPECT_EQ(runCli({"movie", pattern, movie.string()}, &noFfmpeg, how), 1);
    EXPECT_NE(noFfmpeg.find("ffmpeg program is not on PATH"), std::string::npos) << noFfmpeg;
  }

  // A gap in the range: the first missing frame is named.
  fs::remove(dir.path() / "seq" / "f.0002.png");
  fs::remove(dir.path() / "seq" / "f.0003.png");
  EXPECT_EQ(run({"movie", pattern, movie.string()}, &out), 1);
  EXPECT_NE(out.find("frame 2 is missing"), std::string::npos) << out;
  EXPECT_NE(out.find("f.0002.png"), std::string::npos) << out;
  writeSequence(dir.path() / "seq", 2, 2, 32, 24);

  // A corrupt frame in the middle: the encoding has started and is abandoned.
  dir.write("seq/f.0003.png", "\x89PNG\r\n\x1a\n this is not a picture");
  EXPECT_EQ(run({"movie", pattern, movie.string()}, &out), 1);
  EXPECT_NE(out.find("f.0003.png"), std::string::npos) << out;
  EXPECT_TRUE(nothingWritten()) << listFiles(dir.path() / "out").front();

  // A frame of another size.
  writeSequence(dir.path() / "seq", 3, 1, 30, 24);
  EXPECT_EQ(run({"movie", pattern, movie.string()}, &out), 1);
  EXPECT_NE(out.find("is 30x24, the first frame 32x24"), std::string::npos) << out;
  EXPECT_TRUE(nothingWritten());

  // An existing movie is replaced only by a whole new one: a failed run leaves it as it was.
  writeSequence(dir.path() / "seq", 3, 1, 32, 24);
  ASSERT_EQ(run({"movie", pattern, movie.string()}, &out), 0) << out;
  const auto before = fs::file_size(movie);
  dir.write("seq/f.0004.png", "broken");
  EXPECT_EQ(run({"movie", pattern, movie.string()}, &out), 1);
  EXPECT_EQ(fs::file_size(movie), before);
  EXPECT_EQ(listFiles(dir.path() / "out"), std::vector<std::string>{"m.mp4"});
  EXPECT_EQ(probe(movie).at("nb_read_frames"), "4");
}

TEST(ContactSheet, LaysTheFramesOutInAGridWithTheirNumbers) {
  TempDir dir;
  writeSequence(dir.path() / "seq", 1, 5, 40, 30);
  std::string out;
  const fs::path sheetPath = dir.path() / "sheet.png";
  ASSERT_EQ(run({"contact-sheet", (dir.path() / "seq" / "f.####.png").string(), sheetPath.string(), "--columns", "2", "--width", "64"}, &out), 0)
      << out;
  const ContactSheetLayout layout = contactSheetLayout(5, 2, 40, 30, 64);
  EXPECT_EQ(layout.columns, 2);
  EXPECT_EQ(layout.rows, 3);
  EXPECT_EQ(layout.tileHeight, 48);
  EXPECT_EQ(layout.margin, 4);
  EXPECT_EQ(layout.labelSize, 10);
  EXPECT_EQ(layout.width, 2 * 64 + 3 * 4);
  EXPECT_EQ(layout.height, 3 * (48 + 19 + 4) + 4);
  const ReviewImage sheet = readReviewImage(sheetPath);
  ASSERT_EQ(sheet.width, layout.width);
  ASSERT_EQ(sheet.height, layout.height);
  const auto pixel = [&](int x, int y) {
    const std::size_t i = (static_cast<std::size_t>(y) * sheet.width + x) * 3;
    return Rgb{sheet.rgb[i], sheet.rgb[i + 1], sheet.rgb[i + 2]};
  };
  for (int index = 0; index < 5; ++index) {
    const int x = layout.tileX(index), y = layout.tileY(index);
    // The tile: the frame's colour at its bottom left, its white square at the top right.
    const Rgb colour = pixel(x + 8, y + layout.tileHeight - 8), expected = frameColour(index + 1);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(colour[k], expected[k], 1) << index;
    for (int k = 0; k < 3; ++k) EXPECT_GT(pixel(x + 64 * 13 / 16, y + 48 * 3 / 16)[k], 230) << index;
    // The label under it: white digits on a black box, centred.
    int white = 0, black = 0;
    for (int ly = y + layout.tileHeight; ly < y + layout.tileHeight + layout.labelHeight; ++ly)
      for (int lx = x; lx < x + layout.tileWidth; ++lx) {
        const Rgb p = pixel(lx, ly);
        white += p[0] > 200 && p[1] > 200 && p[2] > 200;
        black += p == Rgb{0, 0, 0};
      }
    EXPECT_GT(white, 5) << index;
    EXPECT_GT(black, 40) << index;
    EXPECT_EQ(pixel(x + 2, y + layout.tileHeight + layout.labelHeight / 2), (Rgb{40, 40, 40})) << index;  // the ground beside it
  }
  // The sixth cell is empty ground.
  EXPECT_EQ(pixel(layout.tileX(5) + 32, layout.tileY(5) + 24), (Rgb{40, 40, 40}));

  // Defaults: as many columns as frames up to 8, tiles 256 wide.
  ASSERT_EQ(run({"contact-sheet", (dir.path() / "seq" / "f.####.png").string(), sheetPath.string(), "--frames", "1-3"}, &out), 0) << out;
  const ContactSheetLayout defaults = contactSheetLayout(3, 0, 40, 30, 256);
  EXPECT_EQ(defaults.columns, 3);
  EXPECT_EQ(defaults.rows, 1);
  const ReviewImage small = readReviewImage(sheetPath);
  EXPECT_EQ(small.width, defaults.width);
  EXPECT_EQ(small.height, defaults.height);
  EXPECT_EQ(contactSheetLayout(97, 0, 1920, 1080, 256).columns, 8);
  EXPECT_EQ(contactSheetLayout(97, 0, 1920, 1080, 256).rows, 13);
  EXPECT_EQ(listFiles(dir.path()), (std::vector<std::string>{"seq/f.0001.png", "seq/f.0002.png", "seq/f.0003.png", "seq/f.0004.png",
                                                             "seq/f.0005.png", "sheet.png"}));
}

TEST(ContactSheet, BadInputsAreClearErrorsAndLeaveNoFile) {
  TempDir dir;
  writeSequence(dir.path() / "seq", 1, 3, 20, 20);
  const std::string pattern = (dir.path() / "seq" / "f.####.png").string();
  const fs::path sheet = dir.path() / "out" / "sheet.png";
  std::string out;
  for (const char* columns : {"0", "-2", "x"}) {
    EXPECT_EQ(run({"contact-sheet", pattern, sheet.string(), "--columns", columns}, &out), 2) << columns;
    EXPECT_NE(out.find("--columns"), std::string::npos) << out;
  }
  EXPECT_EQ(run({"contact-sheet", pattern, sheet.string(), "--width", "4"}, &out), 2);
  EXPECT_EQ(run({"contact-sheet", (dir.path() / "none.####.png").string(), sheet.string()}, &out), 1);
  EXPECT_NE(out.find("no file matches"), std::string::npos) << out;
  EXPECT_EQ(run({"contact-sheet", pattern, (dir.path() / "out" / "sheet.nosuchformat").string()}, &out), 1);
  EXPECT_NE(out.find("no image format"), std::string::npos) << out;
  const fs::path file = dir.write("plain.txt", "x");
  EXPECT_EQ(run({"contact-sheet", pattern, (file / "sheet.png").string()}, &out), 1);
  EXPECT_NE(out.find("cannot create the folder"), std::string::npos) << out;
  dir.write("seq/f.0002.png", "not a png");
  EXPECT_EQ(run({"contact-sheet", pattern, sheet.string()}, &out), 1);
  EXPECT_NE(out.find("f.0002.png"), std::string::npos) << out;
  EXPECT_TRUE(listFiles(dir.path() / "out").empty());
}
