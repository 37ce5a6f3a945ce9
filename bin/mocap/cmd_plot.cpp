// SPDX-License-Identifier: MIT
// mocap plot IN --joint NAME [--order XYZ|...|quat] [--compare OTHER] -o OUT.png [--width W
//            --height H] [--json]: a PNG of one joint's local rotation over time, as Euler angles
// in degrees (continuous across frames) or quaternion components; --compare overlays the same
// joint of a second motion, dashed.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "cli_pictures.h"
#include "command.h"
#include "mocap/pictures/plot.h"
#include "mocap/skeleton/euler.h"

namespace mocap::cli {
namespace {

struct PlotArgs {
  std::string file, joint, order, compare, out;
  int width = 960, height = 540;
  bool json = false;
  InputOptions input;
};

// Colours per curve: x red, y green, z blue, w (quaternions) dark grey.
constexpr pictures::Rgb kAxisColors[4] = {{0.85, 0.15, 0.1}, {0.1, 0.6, 0.15}, {0.1, 0.3, 0.9}, {0.3, 0.3, 0.3}};

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Levenshtein distance, case-insensitive.
size_t EditDistance(const std::string& a, const std::string& b) {
  const std::string x = Lower(a), y = Lower(b);
  std::vector<size_t> row(y.size() + 1);
  for (size_t j = 0; j <= y.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= x.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= y.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (x[i - 1] == y[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[y.size()];
}

// Up to five joint names nearest `name`: those containing it (any case) or within a third of
// its length in edit distance, nearest first.
std::vector<std::string> CloseNames(const Skeleton& skeleton, const std::string& name) {
  std::vector<std::pair<size_t, std::string>> scored;
  for (const std::string& candidate : skeleton.names) {
    const size_t d = EditDistance(name, candidate);
    const bool contains = !name.empty() && Lower(candidate).find(Lower(name)) != std::string::npos;
    if (contains || d <= std::max<size_t>(2, name.size() / 3)) scored.emplace_back(contains ? 0 : d, candidate);
  }
  std::stable_sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  for (size_t i = 0; i < scored.size() && i < 5; ++i) out.push_back(scored[i].second);
  return out;
}

// The joint's index, or a usage error naming the close names (or the first joints).
std::optional<int32_t> FindJointOrExplain(const Skeleton& skeleton, const std::string& name, const std::string& file) {
  if (const std::optional<int32_t> j = skeleton.FindJoint(name)) return j;
  std::vector<std::string> shown = CloseNames(skeleton, name);
  std::string message = file + ": no joint named '" + name + "'";
  const bool close = !shown.empty();
  for (size_t i = 0; !close && i < skeleton.names.size() && i < 8; ++i) shown.push_back(skeleton.names[i]);
  if (!shown.empty()) message += close ? "; close names: " : "; its joints include: ";
  for (size_t i = 0; i < shown.size(); ++i) message += (i ? ", " : "") + shown[i];
  UsageError("plot", message);
  return std::nullopt;
}

// One motion's curves of joint `j`: Euler angles in degrees, each frame's triple the one nearest
// the previous frame's (no jumps of 360 degrees or between the two branches), or quaternion
// components with consecutive quaternions in one hemisphere.
std::vector<pictures::Curve> JointCurves(const Clip& clip, int32_t j, std::optional<EulerOrder> order,
                                         const std::string& file_label, bool dashed) {
  static const char* kEulerNames[3] = {"X angle", "Y angle", "Z angle"};
  static const char* kQuatNames[4] = {"x", "y", "z", "w"};
  const int count = order ? 3 : 4;
  std::vector<pictures::Curve> curves(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    pictures::Curve& c = curves[static_cast<size_t>(k)];
    c.label = std::string(order ? kEulerNames[k] : kQuatNames[k]) + "  " + file_label + (dashed ? " (dashed)" : "");
    c.color = kAxisColors[k];
    c.dashed = dashed;
  }
  Vec3 previous = Vec3::Zero();
  Quat previous_q = Quat::Identity();
  for (int64_t f = 0; f < clip.frame_count; ++f) {
    const Quat q = clip.rotations[clip.index(f, j)];
    const double t = static_cast<double>(f) * clip.frame_time_s;
    if (order) {
      previous = f == 0 ? EulerFromQuat(q, *order) : EulerFromMatrixNear(q.toRotationMatrix(), *order, previous);
      for (int k = 0; k < 3; ++k) {
        curves[static_cast<size_t>(k)].x.push_back(t);
        curves[static_cast<size_t>(k)].y.push_back(previous[k] * 180.0 / kPi);
      }
    } else {
      const Quat h = f > 0 && previous_q.dot(q) < 0 ? QuatFromXYZW(-q.x(), -q.y(), -q.z(), -q.w()) : q;
      const double c[4] = {h.x(), h.y(), h.z(), h.w()};
      for (int k = 0; k < 4; ++k) {
        curves[static_cast<size_t>(k)].x.push_back(t);
        curves[static_cast<size_t>(k)].y.push_back(c[k]);
      }
      previous_q = h;
    }
  }
  return curves;
}

// --order, else the joint's order in the source (BVH/ASF channels), else ZYX.
std::optional<EulerOrder> ChooseOrder(const PlotArgs& args, const formats::LoadedMotion& loaded, int32_t j,
                                      bool& is_quat, int& exit_code) {
  is_quat = Lower(args.order) == "quat";
  exit_code = kExitOk;
  if (is_quat) return std::nullopt;
  if (!args.order.empty()) {
    if (const std::optional<EulerOrder> order = ParseEulerOrder(args.order)) return order;
    exit_code = UsageError("plot", "--order: expected XYZ, XZY, YXZ, YZX, ZXY, ZYX or quat, got '" + args.order + "'");
    return std::nullopt;
  }
  const auto& channels = loaded.source.channels;
  if (static_cast<size_t>(j) < channels.size()) {
    const std::optional<EulerOrder> order = formats::RotationOrderOfChannels(channels[static_cast<size_t>(j)]);
    if (order) return order;
  }
  return EulerOrder::kZYX;
}

void PrintLayout(const PlotArgs& args, const pictures::PlotLayout& l, const std::string& order,
                 const std::vector<pictures::Curve>& curves) {
  nlohmann::ordered_json out;
  out["out"] = args.out;
  out["joint"] = args.joint;
  out["order"] = order;
  out["width"] = args.width;
  out["height"] = args.height;
  out["plot_area"] = {{"left", l.left}, {"top", l.top}, {"right", l.right}, {"bottom", l.bottom}};
  out["x_range"] = {l.x_min, l.x_max};
  out["y_range"] = {l.y_min, l.y_max};
  nlohmann::ordered_json labels = nlohmann::ordered_json::array();
  for (const pictures::Curve& c : curves) labels.push_back(c.label);
  out["curves"] = std::move(labels);
  std::fputs(JsonText(out).c_str(), stdout);
}

int RunPlot(const PlotArgs& args) {
  if (args.width < 200 || args.height < 150 || args.width > 8192 || args.height > 8192) {
    return UsageError("plot", "--width and --height: from 200 x 150 to 8192 x 8192 pixels");
  }
  if (const int rc = CheckPngOutput("plot", args.out); rc != kExitOk) return rc;
  int exit_code = kExitOk;
  const std::optional<formats::LoadedMotion> loaded = LoadForCommand(args.file, args.input, exit_code);
  if (!loaded) return exit_code;
  const std::optional<int32_t> joint = FindJointOrExplain(loaded->motion.skeleton, args.joint, args.file);
  if (!joint) return kExitUsage;
  bool is_quat = false;
  const std::optional<EulerOrder> order = ChooseOrder(args, *loaded, *joint, is_quat, exit_code);
  if (exit_code != kExitOk) return exit_code;

  const std::string label = std::filesystem::path(args.file).filename().string();
  std::vector<pictures::Curve> curves = JointCurves(loaded->motion.clip, *joint, order, label, false);
  if (!args.compare.empty()) {
    const std::optional<formats::LoadedMotion> other = LoadForCommand(args.compare, args.input, exit_code);
    if (!other) return exit_code;
    const std::optional<int32_t> other_joint = FindJointOrExplain(other->motion.skeleton, args.joint, args.compare);
    if (!other_joint) return kExitUsage;
    for (pictures::Curve& c : JointCurves(other->motion.clip, *other_joint, order,
                                          std::filesystem::path(args.compare).filename().string(), true)) {
      curves.push_back(std::move(c));
    }
  }

  const std::string order_name = order ? EulerOrderName(*order) : "quat";
  pictures::PlotSpec spec;
  spec.title = args.joint + ": local rotation, " +
               (order ? "Euler " + order_name + " (the order the axes are applied)" : std::string("quaternion"));
  spec.x_label = "time (seconds from the start of each motion)";
  spec.y_label = order ? "degrees" : "quaternion component";
  spec.width = args.width;
  spec.height = args.height;
  spec.curves = std::move(curves);
  pictures::PlotLayout layout;
  std::string png, error;
  if (!pictures::DrawPlot(spec, layout, png, error)) {
    std::fprintf(stderr, "mocap plot: error: %s: %s\n", args.out.c_str(), error.c_str());
    return kExitFailure;
  }
  if (const int rc = WritePng("plot", args.out, png); rc != kExitOk) return rc;
  if (args.json) PrintLayout(args, layout, order_name, spec.curves);
  return kExitOk;
}

void SetupPlot(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<PlotArgs>(app, "plot", "PNG of one joint's local rotation curves over time", exit_code,
                                             RunPlot);
  cmd->add_option("IN", args->file, "Motion file")->required();
  cmd->add_option("--joint", args->joint, "The joint to plot (its name in IN)")->required();
  cmd->add_option("--order", args->order,
                  "XYZ, XZY, YXZ, YZX, ZXY, ZYX (Euler angles in degrees, named by the axis applied first) or quat "
                  "(x y z w); default: the joint's order in the file (BVH, ASF channels), else ZYX");
  cmd->add_option("--compare", args->compare, "A second motion whose same joint is drawn dashed over the first");
  cmd->add_option("-o,--output", args->out, "OUT.png")->required();
  cmd->add_option("--width", args->width, "Picture width in pixels")->capture_default_str();
  cmd->add_option("--height", args->height, "Picture height in pixels")->capture_default_str();
  cmd->add_flag("--json", args->json,
                "Print the plot area (pixels) and axis ranges as JSON on stdout, once the picture is written");
  args->input.Register(*cmd);
}

MOCAP_REGISTER_COMMAND(45, SetupPlot);

}  // namespace
}  // namespace mocap::cli
