// SPDX-License-Identifier: MIT
// glTF 2.0 (.gltf + .bin / data: URIs, .glb): a decoded document that mirrors the file, node
// evaluation at arbitrary times, the canonical mapping into Skeleton + Clip + skinned meshes,
// and a validator-clean writer.
//
// Reading (ReadGltfFile / ParseGltf):
//  - tinygltf does the JSON and buffer decoding; image decoding is unreachable (no image bytes
//    are ever read or stored). External buffers resolve only inside the input file's folder:
//    `..` components, absolute paths, schemes (anything but data:), percent-escapes that decode
//    to any of those, `\`, `:`, `~`/`$` prefixes and NUL bytes are refused (GLTF407).
//  - Our own semantic validation follows (accessor ranges incl. stride and count overflow, node
//    graph cycles and multiple parents, skins, animation samplers, non-decreasing key times).
//    Every diagnostic carries a JSON pointer ("/accessors/7") and, for GLB structure, a byte
//    offset.
//  - Values are kept as written (glTF metres, +Y up); accessor data are decoded to double
//    (normalized integers mapped per the spec) with sparse substitution applied.
//
// Sampling (spec semantics, as three.js): STEP holds the key at or before t; LINEAR lerps
// translation/scale/weights and slerps rotation along the shortest arc; CUBICSPLINE is the
// Hermite spline with tangents scaled by the key interval; rotation results are normalized.
// Times outside the key range clamp to the first/last key. A property that an animation does
// not drive keeps the node's rest value.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/formats/motion_file.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/frame_rate.h"
#include "mocap/skeleton/transform.h"
#include "mocap/skin/skinned_mesh.h"

namespace mocap::formats {

// ---------------------------------------------------------------------------------------------
// Document

struct GltfNode {
  std::string name;                // as written (may be empty)
  int32_t parent = -1;             // node index, -1 for a root
  std::vector<int32_t> children;   // as written
  Transform rest;                  // TRS, or the decomposed matrix
  bool has_matrix = false;         // written as `matrix`
  Mat4 matrix = Mat4::Identity();  // parent_from_node at rest (TRS composed when !has_matrix)
  int32_t mesh = -1;
  int32_t skin = -1;
  std::vector<double> weights;     // morph weights written on the node (may be empty)
  bool in_default_scene = false;   // reachable from the default scene (scene 0 if none given)
  bool end_site_hint = false;      // extras.mocap_end_site == true (written by WriteGltf)
  // extras.mocap_units_node (WriteGltf with keep_units_node): the unit and axes of the nodes
  // below it, which this node's rotation and scale turn into glTF's.
  std::optional<CoordinateSystem> units_hint;
};

enum class GltfPath : uint8_t { kTranslation, kRotation, kScale, kWeights };
enum class GltfInterpolation : uint8_t { kStep, kLinear, kCubicSpline };

struct GltfTrack {
  int32_t node = -1;
  GltfPath path = GltfPath::kRotation;
  GltfInterpolation interpolation = GltfInterpolation::kLinear;
  int32_t components = 4;          // 3 (T, S), 4 (R), morph target count (weights)
  std::vector<double> times;       // #K seconds, non-decreasing
  // #K * components values; CUBICSPLINE: #K * 3 * components (in-tangent, value, out-tangent)
  std::vector<double> values;
};

struct GltfAnimation {
  std::string name;                // may be empty
  std::vector<GltfTrack> tracks;   // one per channel, in channel order
  double duration_s = 0;           // largest key time (0 if no keys)
  double first_key_s = 0;          // smallest key time
};

struct GltfSkin {
  std::string name;
  std::vector<int32_t> joints;             // node indices
  std::vector<Mat4> inverse_bind;          // one per joint (identity when not given)
  int32_t skeleton = -1;                   // `skeleton` node, -1 if not given
};

// One primitive of one mesh (triangles as written; other modes keep no triangles).
struct GltfPrimitive {
  int32_t mesh = -1;                       // mesh index
  int32_t primitive = -1;                  // index within the mesh
  std::string mesh_name;
  skin::Mesh geometry;                     // POSITION, NORMAL, TEXCOORD_0, indices, morph targets
  // All JOINTS_n/WEIGHTS_n sets merged per vertex (zero weights dropped), as written:
  // joint indices refer to the skin's joint list of the node that instantiates the mesh.
  skin::VariableInfluences influences;
  int32_t influence_sets = 0;              // number of JOINTS_n/WEIGHTS_n pairs
};

struct GltfAsset {
  std::string file;                        // as given by the caller
  std::vector<GltfNode> nodes;             // file order
  std::vector<std::vector<int32_t>> scenes;  // root nodes per scene
  int32_t default_scene = -1;              // `scene`, -1 if not given
  std::vector<int32_t> topological_order;  // every node, parents before children
  std::vector<GltfSkin> skins;
  std::vector<GltfPrimitive> primitives;   // every primitive of every mesh, mesh-major
  std::vector<GltfAnimation> animations;
  std::string generator;
  std::string copyright;
};

struct GltfReadOptions {
  bool strict = false;              // warnings become errors
  Limits limits;
  bool allow_external_files = true; // false: only data: URIs and the GLB chunk (untrusted mode)
};

// Reads a .gltf or .glb file. External buffers resolve inside the file's folder only. With
// `sha256`, also the SHA-256 of the file's bytes (provenance; not of the buffers it names).
ParseResult<GltfAsset> ReadGltfFile(const std::string& path, const GltfReadOptions& options,
                                    std::string* sha256 = nullptr);

// Parses in-memory bytes (.glb when they start with "glTF", else JSON). `base_dir` is the
// folder for external buffers; empty = no external files at all.
ParseResult<GltfAsset> ParseGltf(std::span<const uint8_t> bytes, std::string_view file_name,
                                 const std::string& base_dir, const GltfReadOptions& options);

// Animation by index ("2") or name; empty text = animation 0. nullopt if not found (or the
// asset has no animation and the text is not empty).
std::optional<int32_t> FindGltfAnimation(const GltfAsset& asset, std::string_view index_or_name);

// ---------------------------------------------------------------------------------------------
// Evaluation at arbitrary times

// Local transforms of every node (node index order) at time t of animation `animation`
// (-1 = rest pose). Undriven properties keep their rest values. `local` gets node_count
// matrices; `morph_weights` (optional) gets one vector per node (its mesh's weights).
void SampleNodeLocal(const GltfAsset& asset, int32_t animation, double t, std::vector<Mat4>& local,
                     std::vector<std::vector<double>>* morph_weights = nullptr);

// World transforms (world_from_node) of every node at each time: out[i * node_count + n].
// Rotations may be taken from these with WorldRotation (handles scale).
std::vector<Mat4> SampleNodeWorld(const GltfAsset& asset, int32_t animation, std::span<const double> times);

// Rotation part of a world matrix as three.js's Matrix4.decompose takes it: the 3x3 block's
// columns normalized (x negated when it reflects), not orthogonalized (DecomposeTrs with an
// infinite tolerance); nullopt when a column is shorter than 1e-12.
std::optional<Quat> WorldRotation(const Mat4& world_from_node);

// World positions of the requested vertices of one primitive skinned by `skin_node` (a node
// with mesh + skin) at time t, per the spec: sum_j w_j * world(joint_j) * ibm_j * (v + morph),
// by skin::Skinner's linear blend in double: the 8 largest weights of a vertex, renormalized
// when their sum is not 0; positions rounded to float32 (the mesh's precision). Returns false
// if the node has no skin, the primitive is not its mesh's or a vertex is out of range.
bool SkinPrimitiveVertices(const GltfAsset& asset, int32_t animation, double t, int32_t skin_node,
                           int32_t primitive_index, std::span<const int32_t> vertices, std::vector<Vec3>& out);

// ---------------------------------------------------------------------------------------------
// Canonical mapping

// One skinned primitive bound to the canonical skeleton. binding.joints are canonical joint
// indices; influences refer to binding.joints (skin joint order).
struct GltfSkinnedPrimitive {
  int32_t mesh_index = -1;
  int32_t node_index = -1;        // the node with mesh + skin
  int32_t primitive_index = -1;
  skin::SkinnedMesh skinned;
};

struct GltfCanonical {
  Skeleton skeleton;                          // every node but the end sites, depth-first
  std::vector<Clip> clips;                    // requested animation(s), uniformly sampled
  std::vector<int32_t> joint_of_node;         // node index -> joint index (-1: an end site)
  std::vector<int32_t> node_of_joint;         // joint index -> node index
  std::vector<GltfSkinnedPrimitive> skinned;  // every primitive of every node with mesh + skin
};

struct GltfCanonicalOptions {
  // Animations to sample: empty = every animation; else indices.
  std::vector<int32_t> animations;
  // Uniform sampling rate. Unset: the animation's own key grid (DefaultGltfSampleGrid), else
  // 30 fps.
  std::optional<FrameRate> sample_rate;
};

// End sites: leaf nodes with end_site_hint that no skin or animation uses become
// Skeleton::end_sites (WriteGltf writes end sites that way), every other node is a joint.
// Joint names: node names; empty or duplicate names become "node_<index>" (a warning each).
// rest_local = node TRS (a matrix that is not TRS-decomposable is a warning: its shear is lost).
// Clip frame f is at start + f * frame time (the grid below, or f / sample_rate); the last frame
// is the first grid time >= duration (clamped).
ParseResult<GltfCanonical> ToCanonical(const GltfAsset& asset, const GltfCanonicalOptions& options);

// The uniform grid ToCanonical samples `animation` on when no rate is given. When every key
// time of every track lies on one grid k * step from a common start, within float32 precision
// (DetectKeyGrid in frame_rate.h, with the tolerance it derives), that grid: frame_time_s = the
// step estimated in double (e.g. 0.0083333 for keys written at k x BVH's 0.0083333, which is not
// 1/120), rate = the rational rate when its grid reproduces every key too (k / 120, k x
// 1001/24000), else 1 / step. A grid finer than 1000 fps, off-grid keys or fewer than two
// distinct key times: 30 fps from 0 (key_tolerance_s = 0). Grid frames within key_tolerance_s
// of a key take that key's value exactly.
struct GltfSampleGrid {
  double start_s = 0;  // earliest grid time >= 0
  double frame_time_s = 0;
  FrameRate rate;
  double key_tolerance_s = 0;
};
GltfSampleGrid DefaultGltfSampleGrid(const GltfAsset& asset, int32_t animation);

// ---------------------------------------------------------------------------------------------
// Writing

struct GltfWriteOptions {
  bool binary = true;                 // .glb; false: .gltf with a .bin beside it (same stem)
  bool step = false;                  // STEP instead of LINEAR interpolation
  std::string generator = "mocapkit";
  // Provenance written to asset.extras: {"source": ..., "source_sha256": ..., "options": ...}.
  std::string source_file;            // path of the source (its file name is written)
  std::string source_sha256;          // SHA-256 of the source's bytes (written when not empty)
  std::string options_text;           // free text (e.g. the command line options)
  // Keep the skeleton in its own unit and axes under a root node "mocap_units" whose rotation
  // and scale turn them into glTF's (extras.mocap_units_node records them), instead of
  // converting every value.
  bool keep_units_node = false;
  // Without skinned meshes, a skin of every joint (below) so that importers build an armature
  // (Blender's imports bare nodes as empties); false: the joints as plain nodes only.
  bool skeleton_skin = true;
};

// Writes skeleton + clips (+ skinned meshes bound to `skeleton`) to `path`.
//  - nodes = joints in skeleton order with their rest TRS, then the end sites as leaf nodes
//    flagged extras.mocap_end_site (ToCanonical turns them back into end sites), then one
//    node per skinned mesh.
//  - per clip one animation: rotation tracks (unit quaternions kept in one hemisphere) where
//    a joint leaves its rest rotation, translation only where animated, scale only where it
//    leaves the rest scale (a motionless clip keeps one rotation track); key times
//    f * frame_time_s in float32, first key exactly 0, strictly increasing (else an error).
//  - skinned meshes: one mesh + skin node each, JOINTS_0/WEIGHTS_0 (+ _1 beyond 4 influences;
//    beyond 8 the smallest are dropped, a kLossy warning), weights renormalized in float32,
//    inverseBindMatrices from the binding (or from the rest pose when the binding has none).
//  - no skinned mesh and options.skeleton_skin: one skin per root joint whose joints are that
//    root's tree in skeleton order (not the end sites; a skin's joints must have a common root)
//    with the rest pose's inverse bind matrices, used by no node (glTF-Validator notes that as
//    an info only), as Blender's own exporter writes a skeleton.
//  - min/max on POSITION and animation inputs, 4-byte alignment, GLB chunks padded.
Diagnostics WriteGltf(const std::string& path, const Skeleton& skeleton, std::span<const Clip> clips,
                      std::span<const skin::SkinnedMesh> skinned_meshes, const GltfWriteOptions& options);

// An animated mesh as one mesh per frame over a shared index list; glTF units (metres, +Y up).
struct GltfMeshSequence {
  std::string name;                 // node/mesh name prefix (empty: "frame")
  uint32_t vertex_count = 0;
  std::vector<uint32_t> triangles;  // 3 per triangle, shared by every frame
  std::vector<double> times_s;      // one per frame, strictly increasing
  std::vector<float> positions;     // frames x vertex_count x 3
  std::vector<float> normals;       // the same size, or empty (then none are written)
};

// Writes `sequence` to .glb or .gltf (+ .bin) as the other glTF writers do (all-or-nothing through the
// project's output transaction, the same asset/provenance fields from GltfWriteOptions). Errors
// (sizes that do not match, times not increasing, non-finite values, over the glTF/size limits) are
// returned, nothing written.
//
// For meshes whose deformation no skin carries (SCAPE bodies). The layout, so that any glTF
// viewer plays it:
//  - frame f is node f with mesh f (both named "<name>_<f>", f zero-padded to the width of the
//    last frame's number), a scene root; its one triangle primitive has its own POSITION (with
//    min/max) and NORMAL accessors and the one index accessor all frames share (16-bit below
//    65,536 vertices, else 32-bit);
//  - nodes other than frame 0 have scale 0, so a viewer that plays no animation shows frame 0;
//  - one animation (named <name>) with a STEP scale channel per frame that shows the frame (scale
//    1) from its key time until the next frame's and hides it (scale 0) otherwise: keys at the
//    previous, its own and the next frame's time with scales 0, 1, 0 (frame 0: 1, 0; the last
//    frame: 0, 1), so before the first time frame 0 shows and after the last the last frame
//    does. A single frame has no animation.
//  - key times are float32 rounded down (toward 0): at a frame's time as given in double, a
//    reader comparing it with the float keys finds that frame's key at or before it and the next
//    frame's after it, so exactly that frame shows.
// Checked before anything is written: vertex_count > 0, at least one frame and one triangle,
// every index below vertex_count, the sizes above, finite values, times >= 0 and strictly
// increasing after the float32 rounding, normals of unit length within 0.00674 (the tolerance of
// glTF-Validator's ACCESSOR_VECTOR3_NON_UNIT), and the binary data below 4 GiB.
// GltfWriteOptions::step and keep_units_node do not apply and are ignored.
Diagnostics WriteGltfMeshSequence(const std::string& path, const GltfMeshSequence& sequence, const GltfWriteOptions& options);

// In-memory variant: the .glb bytes (options.binary is ignored).
std::string WriteGlbBytes(const Skeleton& skeleton, std::span<const Clip> clips,
                          std::span<const skin::SkinnedMesh> skinned_meshes, const GltfWriteOptions& options,
                          Diagnostics& diagnostics);

// What LoadGltfFile says of its source beside the motion (SourceInfo::format_source): the glTF
// node of every joint, for callers that compare joints with node data (three.js oracles).
struct GltfMotionSource : FormatSource {
  std::vector<int32_t> node_of_joint;
};

// The .gltf/.glb entry points behind LoadMotion / SaveMotion (mocap/formats/motion_io.h).
ParseResult<LoadedMotion> LoadGltfFile(const std::string& path, const LoadOptions& options);
Diagnostics SaveGltfFile(const std::string& path, const Motion& motion, const SaveOptions& options);
// The same, converting `motion` to glTF's coordinates in place (ToWriterCoordinatesInPlace)
// instead of into a copy; the file and diagnostics are SaveGltfFile's. Afterwards `motion` is
// in glTF's coordinates (unchanged where they were already, or with keep_units_node).
Diagnostics SaveGltfFileInPlace(const std::string& path, Motion& motion, const SaveOptions& options);

}  // namespace mocap::formats
