// SPDX-License-Identifier: MIT
// Progress of long library work, for front ends that show it (the CLI's progress bar). A front
// end makes a ProgressSink current for the calling thread (ProgressScope); library loops report
// through a ProgressStage, which costs a branch per update when no sink is current and reports
// at most every 1/256 of its total when one is. Work on other threads reports nothing (the
// stage belongs to the thread that made it). Stages may nest; each reports under its own name.
#pragma once

#include <cstdint>
#include <string_view>

namespace mocap {

class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  // `stage` names the work ("reading", "converting", "retargeting", "writing"); 0 <= done <= total.
  virtual void Report(std::string_view stage, int64_t done, int64_t total) = 0;
};

// Makes `sink` the calling thread's current sink for this scope's lifetime.
class ProgressScope {
 public:
  explicit ProgressScope(ProgressSink& sink);
  ~ProgressScope();
  ProgressScope(const ProgressScope&) = delete;
  ProgressScope& operator=(const ProgressScope&) = delete;

 private:
  ProgressSink* previous_;
};

// The calling thread's current sink, or null.
ProgressSink* CurrentProgressSink();

class ProgressStage {
 public:
  // `name` must outlive the stage (a string literal).
  ProgressStage(std::string_view name, int64_t total);
  ~ProgressStage();  // reports the stage done
  ProgressStage(const ProgressStage&) = delete;
  ProgressStage& operator=(const ProgressStage&) = delete;

  void Update(int64_t done) {
    if (sink_ != nullptr && done >= next_) Report(done);
  }

 private:
  void Report(int64_t done);
  ProgressSink* sink_;
  std::string_view name_;
  int64_t total_;
  int64_t step_;
  int64_t next_ = 0;
};

}  // namespace mocap
