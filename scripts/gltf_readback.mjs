// SPDX-License-Identifier: MIT
// Independent readings of .glb/.gltf files for the tests: the Khronos glTF-Validator and
// three.js's GLTFLoader + AnimationMixer (npm gltf-validator and three, installed by
// scripts/install-deps.sh under build-tools/).
//   node scripts/gltf_readback.mjs REQUEST.json
// REQUEST: [{"file": PATH, "times": [seconds, ...]}, ...]. Prints one JSON array with, per file:
//   {"file", "validator": {numErrors, numWarnings, numInfos, numHints, messages},
//    "nodes": [{"name", "parent", "skinned", "extras"}]  by glTF node index: the node's glTF
//                            name, the index of its parent node (null under the scene), extras
//    "skins": [{"node", "joints": [node index, ...]}],
//    "animations": [{"name", "duration", "tracks": [{"node", "property", "keys"}]}]  property:
//                            three.js's (position, quaternion, scale, morphTargetInfluences),
//    "times", "world_positions": [[[x, y, z] per node] per time],
//    "world_rotations": [[[x, y, z, w] per node] per time],
//    "skinned": [{"node", "vertex_count", "positions": [[x, y, z, x, y, z, ...] per time]}],
//    "visible_meshes": [[{"node", "positions": [x, y, z, ...]}] per time]}
// Animation 0 plays once at weight 1 and is clamped at its end (as in shared/oracles/gltf);
// skinned positions are world positions (three.js skinning, four influences per vertex).
// visible_meshes: the meshes without skin whose world matrix is not singular (a mesh sequence
// hides the frames it does not show with scale 0), their vertices in world positions.
// External buffers are read only from the file's own folder.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

import { validateFile } from './gltf_validate.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const modules = path.join(here, '..', 'build-tools', 'node_modules', 'three');
const THREE = await import(pathToFileURL(path.join(modules, 'build', 'three.module.js')).href);
const { GLTFLoader } = await import(pathToFileURL(path.join(modules, 'examples', 'jsm', 'loaders', 'GLTFLoader.js')).href);

// three.js loads a .gltf's buffers with fetch(), which in node has no file: URLs.
let assetFolder = '';
const nativeFetch = globalThis.fetch;
globalThis.fetch = async (input, init) => {
  const url = typeof input === 'string' ? input : input.url;
  if (!url.startsWith('file:')) return nativeFetch(input, init);
  const resolved = path.resolve(fileURLToPath(url));
  if (!resolved.startsWith(assetFolder + path.sep)) throw new Error(`${resolved}: outside the asset folder`);
  return new Response(fs.readFileSync(resolved));
};
// FileLoader reports progress with the browser's ProgressEvent, which node lacks.
globalThis.ProgressEvent ??= class ProgressEvent {
  constructor(type, init) {
    Object.assign(this, { type }, init);
  }
};

// The loaded asset of `file`, through GLTFLoader.parse (also used by gltf_skeleton_height.mjs).
export function load(file) {
  const bytes = fs.readFileSync(file);
  assetFolder = path.dirname(path.resolve(file));
  const isGlb = path.extname(file).toLowerCase() === '.glb';
  const data = isGlb ? bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) : bytes.toString('utf8');
  return new Promise((resolve, reject) => {
    new GLTFLoader().parse(data, pathToFileURL(assetFolder).href + '/', resolve, reject);
  });
}

// Every object that is a glTF node, by node index.
function nodesByIndex(gltf) {
  const nodes = [];
  gltf.scene.traverse((o) => {
    const a = gltf.parser.associations.get(o);
    if (a && a.nodes !== undefined) nodes[a.nodes] = o;
  });
  return nodes;
}

function describe(gltf, nodes) {
  const index = (o) => {
    const a = o && gltf.parser.associations.get(o);
    return a && a.nodes !== undefined ? a.nodes : null;
  };
  const out = { nodes: [], skins: [], animations: [] };
  nodes.forEach((o, i) => {
    const { name, ...extras } = o.userData;
    out.nodes[i] = { name: name ?? null, parent: index(o.parent), skinned: Boolean(o.isSkinnedMesh), extras };
    if (o.isSkinnedMesh) out.skins.push({ node: i, joints: o.skeleton.bones.map(index) });
  });
  // A track is named after its node's three.js name (sanitized, unique) and property.
  const byName = new Map(nodes.map((o, i) => [o.name, i]));
  for (const clip of gltf.animations) {
    const tracks = clip.tracks.map((t) => {
      const dot = t.name.lastIndexOf('.');
      return { node: byName.get(t.name.slice(0, dot)) ?? null, property: t.name.slice(dot + 1), keys: t.times.length };
    });
    out.animations.push({ name: clip.name, duration: clip.duration, tracks });
  }
  return out;
}

// The meshes without skin that show (world matrix not singular), with their world vertices.
function visibleMeshes(nodes) {
  const visible = [];
  const p = new THREE.Vector3();
  nodes.forEach((o, i) => {
    if (!o.isMesh || o.isSkinnedMesh || o.matrixWorld.determinant() === 0) return;
    const attribute = o.geometry.attributes.position;
    const flat = [];
    for (let v = 0; v < attribute.count; ++v) {
      p.fromBufferAttribute(attribute, v).applyMatrix4(o.matrixWorld);
      flat.push(p.x, p.y, p.z);
    }
    visible.push({ node: i, positions: flat });
  });
  return visible;
}

// World transforms of every node and skinned vertices at `times`.
function sample(gltf, nodes, times) {
  const out = { times, world_positions: [], world_rotations: [], skinned: [], visible_meshes: [] };
  const meshes = nodes.map((o, i) => [o, i]).filter(([o]) => o.isSkinnedMesh);
  for (const [, i] of meshes) out.skinned.push({ node: i, vertex_count: nodes[i].geometry.attributes.position.count, positions: [] });
  let mixer = null;
  let action = null;
  if (gltf.animations.length > 0) {
    mixer = new THREE.AnimationMixer(gltf.scene);
    action = mixer.clipAction(gltf.animations[0]);
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.play();
  }
  const p = new THREE.Vector3();
  const q = new THREE.Quaternion();
  const s = new THREE.Vector3();
  for (const t of times) {
    if (mixer) {
      // A time at or past the end pauses the clamped action, and a paused action ignores later
      // setTime calls: each time starts from a reset action.
      action.reset();
      mixer.setTime(t);
    }
    gltf.scene.updateMatrixWorld(true);
    const positions = [];
    const rotations = [];
    for (const o of nodes) {
      o.matrixWorld.decompose(p, q, s);
      positions.push([p.x, p.y, p.z]);
      rotations.push([q.x, q.y, q.z, q.w]);
    }
    out.world_positions.push(positions);
    out.world_rotations.push(rotations);
    meshes.forEach(([mesh], m) => {
      const attribute = mesh.geometry.attributes.position;
      const flat = [];
      for (let v = 0; v < attribute.count; ++v) {
        p.fromBufferAttribute(attribute, v);
        mesh.applyBoneTransform(v, p);
        p.applyMatrix4(mesh.matrixWorld);
        flat.push(p.x, p.y, p.z);
      }
      out.skinned[m].positions.push(flat);
    });
    out.visible_meshes.push(visibleMeshes(nodes));
  }
  return out;
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const requests = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
  const results = [];
  for (const request of requests) {
    const validator = await validateFile(request.file);
    let reading;
    try {
      const gltf = await load(request.file);
      const nodes = nodesByIndex(gltf);
      reading = { ...describe(gltf, nodes), ...sample(gltf, nodes, request.times || []) };
    } catch (error) {
      reading = { error: String(error) };
    }
    results.push({ file: request.file, validator, ...reading });
  }
  console.log(JSON.stringify(results));
}
