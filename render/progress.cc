#include "render/progress.h"

#include <unistd.h>

#include <cstdio>

namespace endoguide {

ProgressBar::ProgressBar(std::string label, int total)
    : label_(std::move(label)),
      total_(total),
      tty_(isatty(2)),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

ProgressBar::~ProgressBar() {
  finish();
}

void ProgressBar::update(int done) {
  if (!tty_ || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - start_ < std::chrono::seconds(1) ||
      (now - last_ < std::chrono::milliseconds(100) && done < total_))
    return;
  last_ = now;
  shown_ = true;
  const int width = 30, filled = total_ > 0 ? width * done / total_ : width;
  std::string bar(filled, '#');
  bar.resize(width, '.');
  const double s = std::chrono::duration<double>(now - start_).count();
  std::fprintf(stderr, "\r%s [%s] %d/%d %.1fs", label_.c_str(), bar.c_str(), done, total_, s);
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (finished_) return;
  finished_ = true;
  if (shown_) std::fprintf(stderr, "\n");
}

}  // namespace endoguide
