#pragma once
// A progress bar on stderr, only when stderr is a terminal and only once
// the work has taken more than a second (short runs stay quiet).
#include <chrono>
#include <string>

namespace endoguide {

class ProgressBar {
 public:
  ProgressBar(std::string label, int total);
  ~ProgressBar();
  void update(int done);  // cheap; redraws at most ~10 times a second
  void finish();

 private:
  std::string label_;
  int total_;
  bool tty_, shown_ = false, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace endoguide
