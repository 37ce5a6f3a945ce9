// SPDX-License-Identifier: MIT
// The viewer of `mocap view` pages. It runs in the page's one inline module right after three.js,
// whose exports are in `mocapThree` (viewer_page.cpp); the data is the JSON element #mocap-data
// (README "mocap view"). A block, so that no name here meets one of three's top-level names.
{
  const THREE = mocapThree;
  const data = JSON.parse(document.getElementById('mocap-data').textContent);
  const frameCount = data.frame_count;

  // base64 of little-endian 32-bit values (every browser's hardware is little-endian).
  const bytesOf = (b64) => {
    const text = atob(b64);
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
    return bytes.buffer;
  };
  const motions = data.motions.map((m) => ({
    ...m,
    jointXyz: new Float32Array(bytesOf(m.joints)),
    siteXyz: new Float32Array(bytesOf(m.sites)),
    vertexXyz: new Float32Array(bytesOf(m.vertices)),
    triangleIndex: new Uint32Array(bytesOf(m.triangles)),
  }));

  // Each motion's box over every frame (joints, end sites and mesh vertices).
  const boxOf = (m) => {
    const box = new THREE.Box3();
    const point = new THREE.Vector3();
    for (const xyz of [m.jointXyz, m.siteXyz, m.vertexXyz]) {
      for (let i = 0; i + 2 < xyz.length; i += 3) box.expandByPoint(point.set(xyz[i], xyz[i + 1], xyz[i + 2]));
    }
    return box;
  };
  const boxes = motions.map(boxOf);
  const size0 = boxes[0].getSize(new THREE.Vector3());
  const extent = Math.max(size0.x, size0.y, size0.z, 1e-6);
  // Side by side: the second starts a quarter of the first's extent right (+X) of the first.
  const offsets = boxes.map((box, k) =>
    k === 0 ? 0 : boxes[0].max.x - box.min.x + 0.25 * extent);

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf3f3f1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a80, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.5);
  sun.position.set(1, 2, 3);
  scene.add(sun);

  const all = new THREE.Box3();
  boxes.forEach((box, k) => all.union(box.clone().translate(new THREE.Vector3(offsets[k], 0, 0))));
  const allSize = all.getSize(new THREE.Vector3());
  const centre = all.getCenter(new THREE.Vector3());

  // The ground: a grid under the lowest point, in cells of a round length (1, 2 or 5 times a
  // power of ten, about a tenth of the extent).
  const step = (() => {
    const raw = Math.max(allSize.x, allSize.z, extent) / 10;
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    return raw / p < 2 ? p : raw / p < 5 ? 2 * p : 5 * p;
  })();
  const cells = 2 * Math.ceil((Math.max(allSize.x, allSize.z) / 2 + 2 * step) / step);
  const grid = new THREE.GridHelper(cells * step, cells, 0x9a9a90, 0xcfcfc8);
  grid.position.set(Math.round(centre.x / step) * step, all.min.y, Math.round(centre.z / step) * step);
  scene.add(grid);

  // Joint spheres in proportion to the figure (its first frame), not to the distance walked.
  const figure = boxOf({jointXyz: motions[0].jointXyz.subarray(0, 3 * motions[0].names.length),
                        siteXyz: motions[0].siteXyz.subarray(0, 3 * motions[0].site_parents.length),
                        vertexXyz: new Float32Array(0)}).getSize(new THREE.Vector3());
  const jointRadius = 0.015 * Math.max(figure.x, figure.y, figure.z, 1e-3 * extent);
  const sphere = new THREE.SphereGeometry(jointRadius, 12, 8);
  const colours = [{bone: 0x1f4fd8, joint: 0xd03020, mesh: 0xc8b8a8}, {bone: 0x138a3a, joint: 0xd08020, mesh: 0xa8b8c8}];
  const matrix = new THREE.Matrix4();

  // Per motion: a group at its offset holding the bones (line segments parent -> child and
  // joint -> end site), one sphere per joint (instanced) and the mesh.
  const drawn = motions.map((m, k) => {
    const group = new THREE.Group();
    group.position.x = offsets[k];
    scene.add(group);
    const pairs = [];
    m.parents.forEach((p, j) => { if (p >= 0) pairs.push([p, j, false]); });
    m.site_parents.forEach((p, e) => pairs.push([p, e, true]));
    const boneGeometry = new THREE.BufferGeometry();
    boneGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(6 * pairs.length), 3));
    const bones = new THREE.LineSegments(boneGeometry, new THREE.LineBasicMaterial({color: colours[k].bone}));
    const joints = new THREE.InstancedMesh(sphere, new THREE.MeshBasicMaterial({color: colours[k].joint}),
                                           m.names.length);
    joints.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    let mesh = null;
    if (m.vertex_count > 0) {
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * m.vertex_count), 3));
      geometry.setIndex(new THREE.BufferAttribute(m.triangleIndex, 1));
      mesh = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({color: colours[k].mesh, side: THREE.DoubleSide,
                                                                    transparent: true, opacity: 0.85}));
      group.add(mesh);
    }
    // Over a mesh the skeleton is drawn last and through it.
    if (mesh) {
      for (const object of [bones, joints]) {
        object.material.depthTest = false;
        object.renderOrder = 1;
      }
    }
    group.add(bones, joints);
    // Bounds change every frame: no culling on stale ones.
    for (const object of [bones, joints, mesh]) if (object) object.frustumCulled = false;
    return {group, pairs, bones, joints, mesh};
  });

  const container = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  renderer.setPixelRatio(window.devicePixelRatio);
  container.appendChild(renderer.domElement);
  // A fixed camera in front of the motions (+Z), a little to their left (+X) and above, far
  // enough for the box of every frame to fit the view.
  const camera = new THREE.PerspectiveCamera(35, 1, extent / 1000, extent * 1000);
  const placeCamera = () => {
    const width = container.clientWidth || 1, height = container.clientHeight || 1;
    renderer.setSize(width, height);
    camera.aspect = width / height;
    const tanV = Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)), tanH = tanV * camera.aspect;
    // The nearest distance along `back` at which every corner of the box is in view, plus 5%.
    const back = new THREE.Vector3(0.25, 0.3, 1).normalize();
    const right = new THREE.Vector3(0, 1, 0).cross(back).normalize();
    const up = back.clone().cross(right);
    let distance = 0;
    for (let corner = 0; corner < 8; ++corner) {
      const c = new THREE.Vector3(corner & 1 ? all.max.x : all.min.x, corner & 2 ? all.max.y : all.min.y,
                                  corner & 4 ? all.max.z : all.min.z).sub(centre);
      const z = c.dot(back);
      distance = Math.max(distance, z + Math.abs(c.dot(right)) / tanH, z + Math.abs(c.dot(up)) / tanV);
    }
    camera.position.copy(centre).addScaledVector(back, 1.05 * distance);
    camera.lookAt(centre);
    camera.updateProjectionMatrix();
    camera.updateMatrixWorld();
  };

  const labels = document.getElementById('labels');
  // Labels only side by side: one motion is the page's title.
  const motionLabels = motions.length < 2 ? [] : motions.map((m, k) => {
    const div = document.createElement('div');
    div.className = 'label';
    div.style.color = '#' + colours[k].bone.toString(16).padStart(6, '0');
    labels.appendChild(div);
    return div;
  });
  const toScreen = (world) => {
    const v = world.clone().project(camera);
    return [(v.x + 1) / 2 * container.clientWidth, (1 - v.y) / 2 * container.clientHeight];
  };
  const placeLabels = () => {
    motionLabels.forEach((div, k) => {
      const box = boxes[k];
      const top = new THREE.Vector3((box.min.x + box.max.x) / 2 + offsets[k], box.max.y + 0.05 * extent,
                                    (box.min.z + box.max.z) / 2);
      const [x, y] = toScreen(top);
      div.style.left = x + 'px';
      div.style.top = y + 'px';
    });
  };

  const state = {frame: 0, playing: false, startMs: 0, startFrame: 0};
  const frameText = document.getElementById('frame-text');
  const scrub = document.getElementById('scrub');
  const playButton = document.getElementById('play');
  document.getElementById('units').textContent =
      `+Y up, +Z forward, unit: ${data.unit}` + (motions.length > 1 ? '; second motion shifted along +X' : '');

  const pose = (f) => {
    drawn.forEach((d, k) => {
      const m = motions[k];
      const J = m.names.length, E = m.site_parents.length;
      const jb = 3 * J * f, sb = 3 * E * f;
      for (let j = 0; j < J; ++j) {
        matrix.makeTranslation(m.jointXyz[jb + 3 * j], m.jointXyz[jb + 3 * j + 1], m.jointXyz[jb + 3 * j + 2]);
        d.joints.setMatrixAt(j, matrix);
      }
      d.joints.instanceMatrix.needsUpdate = true;
      d.joints.computeBoundingSphere();  // the raycaster culls by it
      const line = d.bones.geometry.attributes.position.array;
      d.pairs.forEach(([p, c, site], i) => {
        for (let a = 0; a < 3; ++a) {
          line[6 * i + a] = m.jointXyz[jb + 3 * p + a];
          line[6 * i + 3 + a] = site ? m.siteXyz[sb + 3 * c + a] : m.jointXyz[jb + 3 * c + a];
        }
      });
      d.bones.geometry.attributes.position.needsUpdate = true;
      if (d.mesh) {
        const n = 3 * m.vertex_count;
        d.mesh.geometry.attributes.position.array.set(m.vertexXyz.subarray(n * f, n * (f + 1)));
        d.mesh.geometry.attributes.position.needsUpdate = true;
        d.mesh.geometry.computeVertexNormals();
      }
      if (motionLabels[k]) motionLabels[k].textContent = `${m.label}  frame ${m.frames[f]}`;
    });
    const m0 = motions[0];
    frameText.textContent = `frame ${m0.frames[f]} (${f + 1} of ${frameCount})  ${m0.times[f].toFixed(3)} s`;
    scrub.value = String(f);
  };

  const draw = () => {
    pose(state.frame);
    renderer.render(scene, camera);
  };
  const setFrame = (i) => {
    state.frame = Math.max(0, Math.min(frameCount - 1, Math.round(Number(i)) || 0));
    draw();
    return state.frame;
  };
  const setPlaying = (playing) => {
    state.playing = playing && frameCount > 1;
    state.startMs = performance.now();
    state.startFrame = state.frame;
    playButton.textContent = state.playing ? 'Pause' : 'Play';
    if (state.playing) requestAnimationFrame(tick);
  };
  const tick = (now) => {
    if (!state.playing) return;
    const advanced = Math.floor((now - state.startMs) / 1000 / data.frame_time);
    const f = (state.startFrame + Math.max(0, advanced)) % frameCount;
    if (f !== state.frame) setFrame(f);
    requestAnimationFrame(tick);
  };

  playButton.addEventListener('click', () => setPlaying(!state.playing));
  scrub.addEventListener('input', () => {
    setPlaying(false);
    setFrame(scrub.value);
  });
  window.addEventListener('keydown', (event) => {
    if (event.code === 'Space' && event.target === document.body) {
      event.preventDefault();
      setPlaying(!state.playing);
    }
  });
  window.addEventListener('resize', () => {
    placeCamera();
    placeLabels();
    draw();
  });

  // Joint names on hover: the nearest joint sphere under the pointer.
  const tooltip = document.getElementById('tooltip');
  const raycaster = new THREE.Raycaster();
  const pointer = new THREE.Vector2();
  const hovered = (clientX, clientY) => {
    const rect = renderer.domElement.getBoundingClientRect();
    pointer.set((clientX - rect.left) / rect.width * 2 - 1, 1 - (clientY - rect.top) / rect.height * 2);
    raycaster.setFromCamera(pointer, camera);
    const hit = raycaster.intersectObjects(drawn.map((d) => d.joints), false)[0];
    if (!hit) return null;
    const k = drawn.findIndex((d) => d.joints === hit.object);
    return {motion: k, joint: hit.instanceId, name: motions[k].names[hit.instanceId]};
  };
  renderer.domElement.addEventListener('pointermove', (event) => {
    const hit = hovered(event.clientX, event.clientY);
    tooltip.hidden = !hit;
    if (!hit) return;
    tooltip.textContent = motions.length > 1 ? `${hit.name} (${motions[hit.motion].label})` : hit.name;
    tooltip.style.left = event.clientX + 12 + 'px';
    tooltip.style.top = event.clientY + 12 + 'px';
  });
  renderer.domElement.addEventListener('pointerleave', () => { tooltip.hidden = true; });

  // Where joint i of motion k is drawn, in the scene's coordinates (the second motion's include
  // its shift along +X).
  const jointWorld = (i, k = 0) => {
    const d = drawn[k];
    d.joints.getMatrixAt(i, matrix);
    d.group.updateMatrixWorld();
    const p = new THREE.Vector3().setFromMatrixPosition(matrix).applyMatrix4(d.group.matrixWorld);
    return [p.x, p.y, p.z];
  };

  // The page's state, for tests and the console (README "mocap view").
  window.mocapView = {
    get frame() { return state.frame; },
    get frameCount() { return frameCount; },
    get playing() { return state.playing; },
    get time() { return motions[0].times[state.frame]; },
    get fileFrame() { return motions[0].frames[state.frame]; },
    unit: data.unit,
    motionCount: motions.length,
    names: (k = 0) => motions[k].names.slice(),
    offset: (k = 0) => offsets[k],
    setFrame: (i) => { setPlaying(false); return setFrame(i); },
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
    jointWorld,
    jointScreen: (i, k = 0) => {
      const [x, y] = toScreen(new THREE.Vector3(...jointWorld(i, k)));
      const rect = renderer.domElement.getBoundingClientRect();
      return [x + rect.left, y + rect.top];
    },
    hovered,
    tooltip: () => (tooltip.hidden ? null : tooltip.textContent),
  };

  placeCamera();
  placeLabels();
  draw();
  window.mocapView.readyMs = performance.now();
  document.body.dataset.ready = 'true';
}
