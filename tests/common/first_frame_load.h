// SPDX-License-Identifier: MIT
// The check of ClipFrames::kFirst (info, validate) that every format's reader tests make: a load
// of the first frame only has the whole load's diagnostics, skeleton, timing and first frame, bit
// for bit, and knows the file's frame count and duration.
#pragma once

#include <gtest/gtest.h>

#include "mocap/formats/motion_file.h"

namespace mocap::test {

// `whole` and `first`: one file loaded with ClipFrames::kAll and kFirst. The caller goes on only
// when both are ok.
inline void ExpectFirstFrameLoadMatches(const ParseResult<formats::LoadedMotion>& whole,
                                        const ParseResult<formats::LoadedMotion>& first) {
  EXPECT_EQ(first.diagnostics.FormatAll(), whole.diagnostics.FormatAll());
  ASSERT_EQ(first.ok(), whole.ok());
  if (!whole.ok()) return;
  const Clip& a = whole.value->motion.clip;
  const Clip& b = first.value->motion.clip;
  EXPECT_EQ(first.value->motion.skeleton.names, whole.value->motion.skeleton.names);
  EXPECT_EQ(first.value->motion.skeleton.parents, whole.value->motion.skeleton.parents);
  EXPECT_EQ(first.value->file_frame_count(), a.frame_count);
  EXPECT_EQ(first.value->source.frame_count, b.frame_count < a.frame_count ? a.frame_count : -1);
  EXPECT_EQ(whole.value->source.frame_count, -1);
  EXPECT_EQ(first.value->file_duration_s(), a.duration_s());
  EXPECT_EQ(b.frame_time_s, a.frame_time_s);
  EXPECT_EQ(b.rate.ToString(), a.rate.ToString());
  EXPECT_EQ(b.translation_animated, a.translation_animated);
  EXPECT_EQ(b.Validate(first.value->motion.skeleton), "");
  for (int32_t j = 0; j < b.joint_count && b.frame_count > 0; ++j) {
    EXPECT_EQ(b.rotations[b.index(0, j)].coeffs(), a.rotations[a.index(0, j)].coeffs()) << j;
    EXPECT_EQ(b.translation(0, j), a.translation(0, j)) << j;
  }
}

}  // namespace mocap::test
