// SPDX-License-Identifier: MIT
// mocap deform-transfer --source-ref A.obj --source-posed B.obj [B2.obj ...] --target-ref C.obj
//                       --markers PAIRS -o OUT(.obj|DIR|.pc2|.mdd)
//   Sumner & Popovic's deformation transfer (mocap/body/deformation_transfer.h): the triangle
//   correspondence from the marker pairs (.cons or JSON), then each posed source onto the target
//   by one solve with the factor of the target's normal equations.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_body_mesh.h"
#include "cli_common.h"
#include "command.h"
#include "mocap/body/deformation_transfer.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct TransferArgs {
  std::string source_ref, target_ref, markers, out;
  std::vector<std::string> source_posed;
  double fps = 30.0;
  bool strict = false;
  uint64_t max_bytes = 1ull << 30;
};

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// One file per frame in DIR (named as the posed sources), an OBJ (a sequence past one frame), PC2 or MDD.
bool WriteFrames(const TransferArgs& args, const skin::Mesh& target, const std::vector<std::vector<float>>& frames,
                 Diagnostics& d) {
  const std::string ext = fs::path(args.out).extension().string();
  skin::Mesh topology = target;
  topology.normals.clear();
  if (ext.empty()) {
    std::error_code ec;
    fs::create_directories(args.out, ec);
    for (size_t f = 0; f < frames.size(); ++f) {
      topology.positions = frames[f];
      if (!formats::WriteObj((fs::path(args.out) / fs::path(args.source_posed[f]).filename()).string(), topology, d)) return false;
    }
    return true;
  }
  std::vector<double> times(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) times[f] = static_cast<double>(f) / args.fps;
  return formats::WriteVertexFrames(args.out, topology, frames, times, 0.0f, d);
}

int RunTransfer(const TransferArgs& args) {
  const std::string ext = fs::path(args.out).extension().string();
  if (!ext.empty() && ext != ".obj" && ext != ".pc2" && ext != ".mdd")
    return UsageError("deform-transfer", "-o " + args.out + ": the output must be .obj, .pc2, .mdd or a folder");
  Diagnostics d;
  const auto finish = [&d]() {
    PrintDiagnostics(d);
    return ExitCodeFor(d);
  };
  const auto source = ReadCheckedMesh(args.source_ref, args.strict, args.max_bytes, d);
  const auto target = ReadCheckedMesh(args.target_ref, args.strict, args.max_bytes, d);
  std::vector<CheckedMesh> posed;
  for (const std::string& p : args.source_posed) {
    auto m = ReadCheckedMesh(p, args.strict, args.max_bytes, d);
    if (m && source && CheckSameTopology(*source, *m, d)) posed.push_back(std::move(*m));
  }
  const auto pairs = ReadVertexPairs(args.markers, args.max_bytes, d);
  if (!source || !target || !pairs || d.HasErrors()) return finish();
  if (!CheckPairRange(*pairs, 0, source->mesh.vertex_count(), "source vertex", d) ||
      !CheckPairRange(*pairs, 1, target->mesh.vertex_count(), "target vertex", d))
    return finish();
  std::vector<body::VertexPair> markers;
  for (const auto& p : pairs->pairs) markers.push_back({p[0], p[1]});
  const body::TriangleMeshView source_view{source->mesh.positions, source->mesh.triangles};
  const body::TriangleMeshView target_view{target->mesh.positions, target->mesh.triangles};
  const Clock::time_point start = Clock::now();
  std::string error;
  const auto correspondence = body::FindTriangleCorrespondence(source_view, target_view, markers, {}, &error);
  std::optional<body::DeformationTransfer> transfer;
  if (correspondence) transfer = body::DeformationTransfer::Factor(source_view, target_view, correspondence->pairs, markers, &error);
  if (!transfer) {
    std::fprintf(stderr, "mocap deform-transfer: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  const double setup_s = Since(start);
  std::vector<std::vector<float>> frames(posed.size(), std::vector<float>(target->mesh.positions.size()));
  body::GradientAgreement agreement;
  ProgressBar progress("transferring", static_cast<int64_t>(posed.size()), 4);
  const Clock::time_point frames_start = Clock::now();
  for (size_t f = 0; f < posed.size(); ++f) {
    transfer->Transfer(posed[f].mesh.positions, frames[f]);
    progress.Update(static_cast<int64_t>(f + 1));
  }
  const double frame_ms = 1e3 * Since(frames_start) / static_cast<double>(posed.size());
  progress.Finish();
  agreement = transfer->Agreement(posed.front().mesh.positions, frames.front());
  if (!WriteFrames(args, target->mesh, frames, d)) return finish();
  PrintDiagnostics(d);
  std::printf("%zu frames of %zu vertices written to %s\n", frames.size(), target->mesh.vertex_count(), args.out.c_str());
  std::printf("correspondence: %zu triangle pairs (%zu source triangles unmatched), fit distance %s; setup %.2f s\n",
              correspondence->pairs.size(), correspondence->unmatched_source,
              FormatDouble(correspondence->mean_fit_distance).c_str(), setup_s);
  std::printf("transfer: %.2f ms per frame; gradient agreement |S - T| / |S| (first frame): mean %.4g median %.4g max %.4g\n",
              frame_ms, agreement.mean, agreement.median, agreement.max);
  return ExitCodeFor(d);
}

void SetupDeformTransfer(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<TransferArgs>(
      app, "deform-transfer", "Transfer the deformations of a source mesh onto a target mesh (Sumner & Popovic 2004)",
      exit_code, RunTransfer);
  cmd->add_option("--source-ref", args->source_ref, "The source in its reference pose (.obj)")->required();
  cmd->add_option("--source-posed", args->source_posed, "The source posed, one or more .obj of its topology")
      ->required()
      ->expected(1, -1);
  cmd->add_option("--target-ref", args->target_ref, "The target in its reference pose (.obj)")->required();
  cmd->add_option("--markers", args->markers, "Vertex pairs source -> target: .cons, or JSON {\"pairs\": [[s, t], ...]}")
      ->required();
  cmd->add_option("-o,--output", args->out, "OUT.obj (a sequence past one pose), DIR, OUT.pc2 or OUT.mdd")->required();
  cmd->add_option("--fps", args->fps, "Frame rate of an .mdd output (default 30)")->check(CLI::Range(1e-6, 1e6));
  cmd->add_flag("--strict", args->strict, "Refuse meshes with warnings (non-manifold edges)");
  cmd->add_option("--max-bytes", args->max_bytes, "Largest input file read (default 1 GiB)");
}

}  // namespace

MOCAP_REGISTER_COMMAND(86, SetupDeformTransfer);

}  // namespace mocap::cli
