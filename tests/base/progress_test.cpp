// SPDX-License-Identifier: MIT
// Progress reports (progress.h): nothing without a sink; with one, a stage reports 0, at most
// about 256 updates, monotonically, and its total at the end; scopes nest and restore.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "mocap/base/progress.h"

namespace mocap {
namespace {

struct Recorder : ProgressSink {
  struct Entry {
    std::string stage;
    int64_t done, total;
  };
  std::vector<Entry> entries;
  void Report(std::string_view stage, int64_t done, int64_t total) override {
    entries.push_back({std::string(stage), done, total});
  }
};

TEST(Progress, NoSinkNoReports) {
  EXPECT_EQ(CurrentProgressSink(), nullptr);
  ProgressStage stage("reading", 1000);
  for (int64_t i = 0; i < 1000; ++i) stage.Update(i);  // nothing to report to
}

TEST(Progress, StagesReportMonotonicallyAndFinishAtTheirTotal) {
  Recorder recorder;
  {
    ProgressScope scope(recorder);
    EXPECT_EQ(CurrentProgressSink(), &recorder);
    ProgressStage stage("writing", 100000);
    for (int64_t i = 0; i < 100000; ++i) stage.Update(i);
  }
  EXPECT_EQ(CurrentProgressSink(), nullptr);
  ASSERT_GE(recorder.entries.size(), 200u);
  EXPECT_LE(recorder.entries.size(), 260u);
  EXPECT_EQ(recorder.entries.front().done, 0);
  EXPECT_EQ(recorder.entries.back().done, 100000);
  for (size_t i = 1; i < recorder.entries.size(); ++i) {
    EXPECT_EQ(recorder.entries[i].stage, "writing");
    EXPECT_EQ(recorder.entries[i].total, 100000);
    EXPECT_GT(recorder.entries[i].done, recorder.entries[i - 1].done);
  }
}

TEST(Progress, ScopesNestAndStagesKeepTheSinkTheyStartedWith) {
  Recorder outer, inner;
  ProgressScope a(outer);
  ProgressStage first("reading", 10);
  {
    ProgressScope b(inner);
    ProgressStage second("converting", 10);
    first.Update(5);
    second.Update(5);
  }
  EXPECT_EQ(CurrentProgressSink(), &outer);
  ASSERT_FALSE(inner.entries.empty());
  for (const auto& e : inner.entries) EXPECT_EQ(e.stage, "converting");
  for (const auto& e : outer.entries) EXPECT_EQ(e.stage, "reading");
  EXPECT_EQ(outer.entries.back().done, 5);
}

}  // namespace
}  // namespace mocap
