// Writes finished frames while the next one renders: EXR compression and PNG encoding take a
// sizeable part of a 1080p frame with every AOV (docs/benchmarks.md, frame_bench), and none of
// it needs the tracer's data once the frame is done.
#pragma once

#include "app/farm.h"
#include "image/image_io.h"
#include "render/frame.h"

#include <chrono>
#include <filesystem>
#include <future>
#include <optional>
#include <string>
#include <vector>

namespace hf::app {

class FrameWriter {
 public:
  using Output = image::OutputFile;
  // What a finished write reports.
  struct Written {
    int frame = 0;
    std::string files;       // the paths, comma-separated
    double seconds = 0;      // from the frame's start (given to submit) to the end of its write
    std::vector<FileDigest> digests;  // with `digest`: each file's size and SHA-256, as written
  };

  // `background`: write on a thread of its own; false writes within submit() (--threads 1 keeps
  // the whole render on one core). `digest`: hash each file once written, on the writer's thread
  // (for --record), reading it back from disk so the digest is of what is really there.
  explicit FrameWriter(bool background, bool digest = false);
  // Waits for a write still in flight (its error, if any, is lost: call wait() to see it).
  ~FrameWriter();
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  // Hands over a finished frame: waits for the previous write, starts writing this one, then
  // returns what the previous one wrote, or throws its error (this frame's write is under way
  // either way). `frame` gets the writer's spare buffer
  // back, to render the next frame into without a new allocation. At most one frame is in
  // flight, so a render holds two frame buffers. `started` is when the frame began (for Written).
  std::optional<Written> submit(int frameNumber, render::Frame& frame, std::vector<Output> outputs, image::FrameInfo info,
                                std::chrono::steady_clock::time_point started);

  // Waits for the write in flight, if any: what it wrote, or throws its error (an ImageError
  // naming the file; nothing half-written stays behind, see image::writeFrame).
  std::optional<Written> wait();

  // The frame number of the write in flight, if any (for error messages).
  std::optional<int> inFlight() const { return pending_.valid() ? std::optional<int>(pendingFrame_) : std::nullopt; }

 private:
  bool background_;
  bool digest_;
  render::Frame buffer_;             // the frame being written (or the spare)
  std::future<Written> pending_;
  int pendingFrame_ = 0;
};

}  // namespace hf::app
