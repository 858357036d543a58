// morphpack: how long library work tells its caller how far it has got.
#pragma once

#include <cstddef>
#include <functional>
#include <mutex>

namespace morphpack {

/// Told that `done` of `total` units of the step `what` ("quantizing", "encoding") are finished.
/// `what` is valid during the call only (copy it to keep it).
/// The library calls it one call at a time (from the calling thread or a worker), with `done`
/// growing from 0 (the step starts) to `total` within a step; a step may start again (a second
/// pass). An empty
/// Progress is never called. What it shows (a tool prints it on a terminal) is the caller's
/// business: the library's results do not depend on it.
using Progress = std::function<void(const char* what, size_t done, size_t total)>;

/// Counts the finished units of one step for a Progress, from any number of threads: it tells
/// 0 when made, then each finish() the count so far, under a lock, so the counts told only grow.
class ProgressCount {
 public:
  ProgressCount(const Progress& progress, const char* what, size_t total)
      : progress_(progress), what_(what), total_(total) {
    if (progress_) progress_(what_, 0, total_);
  }
  void finish() {
    if (!progress_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    progress_(what_, ++done_, total_);
  }

 private:
  const Progress& progress_;
  const char* what_;
  size_t total_;
  size_t done_ = 0;
  std::mutex mutex_;
};

}  // namespace morphpack
