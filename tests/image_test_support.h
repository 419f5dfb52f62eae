// What the image-stage tests (exr_test, image_io_test, image_compare_test, compositing_test) share:
// a scratch directory per test (ImageTest), frames made from a function of pixel and channel, a
// PNG's bytes as stored, and a shell command's output (the oiiotool checks).
#pragma once

#include "image/image_io.h"
#include "render/frame.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace hf::image::testing {

namespace fs = std::filesystem;
using hf::render::Frame;

inline constexpr float kInf = std::numeric_limits<float>::infinity();

// A fresh directory per test, removed afterwards.
class ImageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device seed;
    dir_ = fs::temp_directory_path() /
           ("hf_image_test-" + std::to_string(::getpid()) + "-" + std::to_string(seed()));
    ASSERT_TRUE(fs::create_directories(dir_));
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  fs::path dir_;
};

// Every entry's file name in `dir`, hidden ones (the temporaries) included.
inline std::set<std::string> namesIn(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename().string());
  return names;
}

inline Frame makeFrame(int width, int height, std::vector<std::string> channels,
                const std::function<float(int x, int y, std::size_t c)>& value) {
  Frame frame;
  frame.width = width;
  frame.height = height;
  frame.channelNames = std::move(channels);
  frame.pixels.resize(static_cast<std::size_t>(width) * height * frame.channelCount());
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (std::size_t c = 0; c < frame.channelCount(); ++c) frame.at(x, y, c) = value(x, y, c);
  return frame;
}

// Values that are exact in half precision, so EXR round trips of colour compare exactly.
inline Frame gradientRgba(int width, int height) {
  return makeFrame(width, height, {"R", "G", "B", "A"}, [](int x, int y, std::size_t c) {
    return c == 3 ? 1.0f : static_cast<float>(x + 2 * y + static_cast<int>(c)) / 16.0f;
  });
}

inline void writeExr(const Frame& frame, const fs::path& path) { hf::image::writeFrame(frame, path, Format::Exr, {}); }

// The 8-bit values exactly as stored (OIIO's PNG reader would premultiply them by alpha otherwise).
inline std::vector<std::uint8_t> readBytes(const fs::path& path, int& channels) {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto input = OIIO::ImageInput::open(path.string(), &config);
  if (!input) throw std::runtime_error("cannot open " + path.string() + ": " + OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();
  channels = spec.nchannels;
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(spec.width) * spec.height * spec.nchannels);
  if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, bytes.data()))
    throw std::runtime_error("cannot read " + path.string());
  return bytes;
}

// Runs `command` through the shell and returns what it printed on stdout and stderr; `status` gets
// the exit status (-1 if it did not exit normally).
inline std::string runCommand(const std::string& command, int& status) {
  std::string output;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) {
    status = -1;
    return output;
  }
  char buffer[4096];
  std::size_t got;
  while ((got = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, got);
  const int raw = ::pclose(pipe);
  status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return output;
}

}  // namespace hf::image::testing
