// SPDX-License-Identifier: MIT
// The SCAPE tests' inputs, made once per build (cached_fixture.h): two small training sets from
// MakeHuman (a: seed 3, 24 poses, 16 shapes over 24 of the 30 targets; b: seed 4, held out, its two
// motion poses and 3 shapes over the other 6 targets) and a model trained on a and measured on b.
#pragma once

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cached_fixture.h"
#include "cli_run.h"

namespace mocap::test {

inline std::filesystem::path MakeHumanDir() { return SharedData() / "body_models" / "makehuman"; }
inline std::string Cmu0101() { return ShellQuote(SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh"); }
inline void WriteText(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// A MakeHuman folder (links to the body's files) at `at` whose targets/ hold every fifth target
// (`held_out`) or the other 24: shapes of the held-out set mix targets training never saw.
inline std::filesystem::path SplitTargets(const std::filesystem::path& at, bool held_out) {
  namespace fs = std::filesystem;
  fs::create_directories(at / "targets");
  for (const char* f : {"base.obj", "default.mhskel", "default_weights.mhw"}) fs::create_symlink(MakeHumanDir() / f, at / f);
  std::vector<fs::path> targets;
  for (const auto& e : fs::directory_iterator(MakeHumanDir() / "targets")) targets.push_back(e.path());
  std::sort(targets.begin(), targets.end());
  for (size_t i = 0; i < targets.size(); ++i) {
    if ((i % 5 == 4) == held_out) fs::create_symlink(targets[i], at / "targets" / targets[i].filename());
  }
  return at;
}

struct ScapeData {
  TempDirGuard dir{"scape"};  // this process's outputs
  std::filesystem::path sets;  // a/, b/, mh_a/, mh_b/ (read-only)
  bool synthesized = false;
  CliRun train;                // the training run (its code, stdout and stderr)
  std::filesystem::path model;
};

inline ScapeData& ScapeDataOfThisProcess() {
  static ScapeData t;
  return t;
}

// The sets only, for the tests that train their own model.
inline const ScapeData& Sets() {
  static const bool done = [] {
    ScapeData& t = ScapeDataOfThisProcess();
    t.sets = CachedFixture("scape_sets_v1", [](const std::filesystem::path& dir) {
      for (auto [name, seed, poses, shapes] : {std::tuple{"a", 3, 24, 16}, std::tuple{"b", 4, 4, 3}}) {
        const std::filesystem::path folder = SplitTargets(dir / (std::string("mh_") + name), seed == 4);
        const CliRun r = RunMocap("scape synth --makehuman " + ShellQuote(folder) + " --poses " + std::to_string(poses) +
                                  " --shapes " + std::to_string(shapes) + " --seed " + std::to_string(seed) +
                                  " --motion " + Cmu0101() + " -o " + ShellQuote(dir / name));
        EXPECT_EQ(r.code, 0) << r.err;
        if (r.code != 0) return false;
      }
      // Held out: the motion frames of set b (its even poses; the odd ones are random poses, which
      // turn joints inside a part that no regression joint sees).
      for (const char* odd : {"pose_0001.obj", "pose_0003.obj"}) std::filesystem::remove(dir / "b" / "poses" / odd);
      return true;
    });
    t.synthesized = !t.sets.empty();
    return true;
  }();
  (void)done;
  return ScapeDataOfThisProcess();
}

// The sets and the model trained on a (variance 0.999), measured on b.
inline const ScapeData& Model() {
  static const bool done = [] {
    ScapeData& t = ScapeDataOfThisProcess();
    const std::filesystem::path sets = Sets().sets;
    if (sets.empty()) return false;
    const std::filesystem::path dir = CachedFixture("scape_model_v1", [&](const std::filesystem::path& at) {
      const std::filesystem::path a = sets / "a", b = sets / "b";
      const CliRun r = RunMocap("scape train --makehuman " + ShellQuote(MakeHumanDir()) + " --poses " +
                                ShellQuote(a / "poses") + " --shapes " + ShellQuote(a / "shapes") + " --test-poses " +
                                ShellQuote(b / "poses") + " --test-shapes " + ShellQuote(b / "shapes") +
                                " --variance 0.999 -o " + ShellQuote(at / "m.scape"));
      WriteText(at / "train.out", r.out);
      WriteText(at / "train.err", r.err);
      WriteText(at / "train.code", std::to_string(r.code));
      return true;  // a failed training is kept: every test then reports its code and messages
    });
    if (dir.empty()) return false;
    t.train.out = ReadText(dir / "train.out");
    t.train.err = ReadText(dir / "train.err");
    const std::string code = ReadText(dir / "train.code");
    t.train.code = code.empty() ? -1 : std::stoi(code);
    t.model = dir / "m.scape";
    std::printf("%s", t.train.out.c_str());
    return true;
  }();
  (void)done;
  return ScapeDataOfThisProcess();
}

}  // namespace mocap::test
