#include "app/frame_writer.h"

#include <exception>
#include <utility>

namespace hf::app {

namespace {
FrameWriter::Written writeAll(int frameNumber, const render::Frame& frame, const std::vector<FrameWriter::Output>& outputs,
                              const image::FrameInfo& info, std::chrono::steady_clock::time_point started, bool digest) {
  FrameWriter::Written written;
  written.frame = frameNumber;
  image::writeFrames(frame, outputs, info);
  for (std::size_t i = 0; i < outputs.size(); ++i) written.files += (i ? ", " : "") + outputs[i].path.string();
  if (digest)
    for (const FrameWriter::Output& output : outputs) written.digests.push_back(digestFile(output.path.string()));
  written.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return written;
}
}  // namespace

FrameWriter::FrameWriter(bool background, bool digest) : background_(background), digest_(digest) {}

FrameWriter::~FrameWriter() {
  if (pending_.valid()) pending_.wait();
}

std::optional<FrameWriter::Written> FrameWriter::wait() {
  if (!pending_.valid()) return std::nullopt;
  std::future<Written> done = std::move(pending_);
  return done.get();  // rethrows the write's error
}

std::optional<FrameWriter::Written> FrameWriter::submit(int frameNumber, render::Frame& frame, std::vector<Output> outputs, image::FrameInfo info,
                                                        std::chrono::steady_clock::time_point started) {
  // A failed previous write is rethrown only once this frame's write has started, so that one
  // bad frame never costs the next one its write.
  std::optional<Written> previous;
  std::exception_ptr previousError;
  try {
    previous = wait();
  } catch (...) {
    previousError = std::current_exception();
  }
  std::swap(buffer_, frame);
  pendingFrame_ = frameNumber;
  if (!background_) {
    std::promise<Written> now;
    try {
      now.set_value(writeAll(frameNumber, buffer_, outputs, info, started, digest_));
    } catch (...) {
      now.set_exception(std::current_exception());
    }
    pending_ = now.get_future();
    if (previousError) std::rethrow_exception(previousError);
    return previous;
  }
  pending_ = std::async(std::launch::async, [this, frameNumber, outputs = std::move(outputs), info = std::move(info), started] {
    return writeAll(frameNumber, buffer_, outputs, info, started, digest_);
  });
  if (previousError) std::rethrow_exception(previousError);
  return previous;
}

}  // namespace hf::app
