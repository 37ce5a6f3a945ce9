// SPDX-License-Identifier: MIT
// The stages a long conversion reports (mocap/base/progress.h), as the CLI's progress bar shows
// them: reading and converting a BVH, retargeting it, converting and writing the result, each
// from 0 to its total in order.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "mocap/base/progress.h"
#include "mocap/formats/motion_io.h"
#include "mocap/retarget/retarget_job.h"
#include "test_data.h"

namespace mocap {
namespace {

struct Recorder : ProgressSink {
  std::vector<std::string> order;                        // stages in the order they started
  std::map<std::string, std::vector<int64_t>> done;      // every report per stage
  std::map<std::string, int64_t> total;
  void Report(std::string_view stage, int64_t d, int64_t t) override {
    const std::string s(stage);
    if (order.empty() || order.back() != s) order.push_back(s);
    done[s].push_back(d);
    total[s] = t;
  }
};

TEST(RetargetProgress, ReadRetargetAndWriteReportTheirStages) {
  MOCAP_REQUIRE_SHARED();
  Recorder recorder;
  ProgressScope scope(recorder);
  auto loaded = formats::LoadMotion((test::SharedData() / "bvh/cmu_cgspeed/01_01.bvh").string(), {});
  ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
  const Motion target = loaded.value->motion;  // onto itself: every joint maps
  const auto outcome = retarget::RetargetMotion(loaded.value->motion, target.skeleton, {}, {});
  ASSERT_TRUE(outcome.ok()) << outcome.diagnostics.FormatAll();
  const auto dir = std::filesystem::temp_directory_path() / ("mocap_progress_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const Diagnostics saved = formats::SaveMotion((dir / "out.bvh").string(), outcome.motion, {});
  std::filesystem::remove_all(dir);
  ASSERT_FALSE(saved.HasErrors()) << saved.FormatAll();

  const std::vector<std::string> expected = {"reading", "converting", "retargeting", "converting", "writing"};
  EXPECT_EQ(recorder.order, expected);
  EXPECT_GT(recorder.total["reading"], 1'000'000);  // the motion rows' bytes
  EXPECT_EQ(recorder.total["retargeting"], 2752);   // frames
  EXPECT_EQ(recorder.total["writing"], 2752);
  for (const auto& [stage, reports] : recorder.done) {
    EXPECT_EQ(reports.back(), recorder.total[stage]) << stage;
    EXPECT_GT(reports.size(), 50u) << stage;  // a bar moves, not jumps
  }
}

}  // namespace
}  // namespace mocap
