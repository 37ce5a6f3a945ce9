// SPDX-License-Identifier: MIT
#include "mocap/base/progress.h"

#include <algorithm>

namespace mocap {
namespace {

thread_local ProgressSink* t_sink = nullptr;

}  // namespace

ProgressScope::ProgressScope(ProgressSink& sink) : previous_(t_sink) { t_sink = &sink; }
ProgressScope::~ProgressScope() { t_sink = previous_; }

ProgressSink* CurrentProgressSink() { return t_sink; }

ProgressStage::ProgressStage(std::string_view name, int64_t total)
    : sink_(t_sink), name_(name), total_(std::max<int64_t>(total, 0)), step_(std::max<int64_t>(total_ / 256, 1)) {
  if (sink_ != nullptr) Report(0);
}

ProgressStage::~ProgressStage() {
  if (sink_ != nullptr) sink_->Report(name_, total_, total_);
}

void ProgressStage::Report(int64_t done) {
  done = std::clamp<int64_t>(done, 0, total_);
  sink_->Report(name_, done, total_);
  next_ = done + step_;
}

}  // namespace mocap
