// Render progress: a bar with frames done, per-frame time and ETA on a terminal; one plain line
// per frame otherwise (logs, CI, farm jobs).
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace hf::app {

class Progress {
 public:
  // `interactive`: redraw one status line (stderr is a terminal). `quiet`: print nothing.
  Progress(int totalFrames, bool interactive, bool quiet, std::FILE* out = stderr);

  void skipped(int frame);                                     // already on disk (--skip-existing)
  void rendered(int frame, double seconds, const std::string& files);
  // A frame that could not be rendered or written: counted, and its error printed (error()).
  void failed(int frame, const std::string& message);
  // "handfactory: error: frame N: message", printed even when quiet, without breaking the status
  // line; counts nothing.
  void error(int frame, const std::string& message);
  // "handfactory: warning: frame N: message", the same way, but not when quiet; counts nothing.
  void warning(int frame, const std::string& message);
  void finish();                                               // ends the status line

  int doneCount() const { return rendered_ + skipped_; }
  int renderedCount() const { return rendered_; }
  int skippedCount() const { return skipped_; }
  int failedCount() const { return failed_; }

 private:
  void draw();
  void print(const char* kind, int frame, const std::string& message);
  int total_;
  bool interactive_;
  bool quiet_;
  std::FILE* out_;
  int rendered_ = 0;
  int skipped_ = 0;
  int failed_ = 0;
  double renderSeconds_ = 0;
  double lastSeconds_ = 0;
};

std::string formatDuration(double seconds);

}  // namespace hf::app
