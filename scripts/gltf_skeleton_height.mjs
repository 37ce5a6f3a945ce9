// SPDX-License-Identifier: MIT
// An independent reading of a .glb/.gltf: three.js's GLTFLoader (npm three, installed by
// scripts/install-deps.sh under build-tools/; loaded through gltf_readback.mjs) loads the file
// and this prints one JSON line, {"height": H, "nodes": N}: the extent along +Y of the world
// positions of every node that is not a mesh, in the scene's default pose (each node's own
// TRS), in glTF units (metres).
//   node scripts/gltf_skeleton_height.mjs FILE.glb
import { load } from './gltf_readback.mjs';

try {
  const gltf = await load(process.argv[2]);
  gltf.scene.updateMatrixWorld(true);
  let lo = Infinity, hi = -Infinity, nodes = 0;
  gltf.scene.traverse((o) => {
    if (o === gltf.scene || o.isMesh || o.isSkinnedMesh || !(o.isBone || o.type === 'Object3D')) return;
    const y = o.matrixWorld.elements[13];  // the translation's y (column-major)
    lo = Math.min(lo, y);
    hi = Math.max(hi, y);
    nodes += 1;
  });
  console.log(JSON.stringify({ height: hi - lo, nodes }));
} catch (error) {
  console.error(String(error));
  process.exit(1);
}
