#include "app/progress.h"

#include <cmath>

namespace hf::app {

std::string formatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  long total = std::lround(seconds);
  char buffer[32];
  if (total >= 3600) std::snprintf(buffer, sizeof buffer, "%ld:%02ld:%02ld", total / 3600, total / 60 % 60, total % 60);
  else std::snprintf(buffer, sizeof buffer, "%ld:%02ld", total / 60, total % 60);
  return buffer;
}

Progress::Progress(int totalFrames, bool interactive, bool quiet, std::FILE* out)
    : total_(totalFrames), interactive_(interactive), quiet_(quiet), out_(out) {
  if (interactive_ && !quiet_) draw();
}

void Progress::skipped(int frame) {
  ++skipped_;
  if (quiet_) return;
  if (interactive_) draw();
  else std::fprintf(out_, "frame %d: exists, skipped (%d/%d)\n", frame, doneCount(), total_);
  std::fflush(out_);
}

void Progress::rendered(int frame, double seconds, const std::string& files) {
  ++rendered_;
  renderSeconds_ += seconds;
  lastSeconds_ = seconds;
  if (quiet_) return;
  if (interactive_) draw();
  else std::fprintf(out_, "frame %d: %.2f s -> %s (%d/%d)\n", frame, seconds, files.c_str(), doneCount(), total_);
  std::fflush(out_);
}

void Progress::failed(int frame, const std::string& message) {
  ++failed_;
  error(frame, message);
}

void Progress::error(int frame, const std::string& message) { print("error", frame, message); }

void Progress::warning(int frame, const std::string& message) {
  if (!quiet_) print("warning", frame, message);
}

void Progress::print(const char* kind, int frame, const std::string& message) {
  const bool redraw = interactive_ && !quiet_;
  if (redraw) std::fprintf(out_, "\r\033[K");  // the message takes the status line's place
  std::fprintf(out_, "handfactory: %s: frame %d: %s\n", kind, frame, message.c_str());
  if (redraw) draw();
  std::fflush(out_);
}

void Progress::draw() {
  constexpr int kWidth = 30;
  int filled = total_ > 0 ? doneCount() * kWidth / total_ : kWidth;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  double perFrame = rendered_ > 0 ? renderSeconds_ / rendered_ : NAN;
  double eta = perFrame * (total_ - doneCount());
  std::string skippedNote = skipped_ ? " (" + std::to_string(skipped_) + " skipped)" : "";
  if (failed_) skippedNote += " (" + std::to_string(failed_) + " FAILED)";
  char lastFrame[32] = "-";
  if (rendered_) std::snprintf(lastFrame, sizeof lastFrame, "%.2f", lastSeconds_);
  std::fprintf(out_, "\r[%s] %d/%d frames%s  %s s/frame  ETA %s\033[K", bar.c_str(), doneCount(), total_, skippedNote.c_str(), lastFrame,
               formatDuration(eta).c_str());
  std::fflush(out_);
}

void Progress::finish() {
  if (quiet_) return;
  if (interactive_) std::fprintf(out_, "\n");
  std::fflush(out_);
}

}  // namespace hf::app
