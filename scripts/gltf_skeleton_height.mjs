// SPDX-License-Identifier: MIT
// An independent reading of a .glb/.gltf: three.js's GLTFLoader (npm three, installed by
// scripts/install-deps.sh under build-tools/) loads the file and this prints one JSON line,
// {"height": H, "nodes": N}: the extent along +Y of the world positions of every node that is
// not a mesh, in the scene's default pose (each node's own TRS), in glTF units (metres).
//   node scripts/gltf_skeleton_height.mjs FILE.glb
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const modules = path.join(here, '..', 'build-tools', 'node_modules', 'three');
const THREE = await import(pathToFileURL(path.join(modules, 'build', 'three.module.js')).href);
const { GLTFLoader } = await import(pathToFileURL(path.join(modules, 'examples', 'jsm', 'loaders', 'GLTFLoader.js')).href);

const file = process.argv[2];
const bytes = fs.readFileSync(file);
const data = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const isGlb = path.extname(file).toLowerCase() === '.glb';
new GLTFLoader().parse(isGlb ? data : bytes.toString('utf8'), path.dirname(file) + '/', (gltf) => {
  gltf.scene.updateMatrixWorld(true);
  let lo = Infinity, hi = -Infinity, nodes = 0;
  const p = new THREE.Vector3();
  gltf.scene.traverse((o) => {
    if (o === gltf.scene || o.isMesh || o.isSkinnedMesh || !(o.isBone || o.type === 'Object3D')) return;
    p.setFromMatrixPosition(o.matrixWorld);
    lo = Math.min(lo, p.y);
    hi = Math.max(hi, p.y);
    nodes += 1;
  });
  console.log(JSON.stringify({ height: hi - lo, nodes }));
}, (error) => {
  console.error(String(error));
  process.exit(1);
});
