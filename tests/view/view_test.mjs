// SPDX-License-Identifier: MIT
// The page of `mocap view` in a real browser: Debian's chromium, headless, driven by puppeteer-core
// (both installed by scripts/install-deps.sh). For a CMU walk the page must load from file://
// with no request beyond itself and no console or page error, and at three frames the joints it
// draws must be where `mocap fk` puts them (to 1e-4 of the motion's extent), and its screenshots
// must show the skeleton there, moving between the frames. Also: joint names on hover, playback.
// A skinned mesh (CesiumMan) must be drawn too.
//   node view_test.mjs MOCAP SHARED_DATA TOOLS_NODE_MODULES
// Prints one line per check and "N passed, M failed"; exits 1 when any check failed.
import {execFileSync} from 'node:child_process';
import fs from 'node:fs';
import {createRequire} from 'node:module';
import os from 'node:os';
import path from 'node:path';

const [mocap, shared, modules] = process.argv.slice(2);
if (!mocap || !shared || !modules) {
  console.error('usage: node view_test.mjs MOCAP SHARED_DATA TOOLS_NODE_MODULES');
  process.exit(2);
}
const bvh = path.join(shared, 'bvh', 'cmu_cgspeed_max', '131_01.bvh');
const cesium = path.join(shared, 'gltf', 'CesiumMan', 'CesiumMan.glb');
if (!fs.existsSync(bvh)) {
  console.log(`skipped: needs the shared data at ${shared} (set MOCAP_SHARED_DIR)`);
  process.exit(77);
}
const require = createRequire(path.join(path.resolve(modules), 'noop.js'));
const puppeteer = require('puppeteer-core');
const {PNG} = require('pngjs');

let passed = 0, failed = 0;
const check = (ok, what) => {
  if (ok) ++passed; else ++failed;
  console.log(`${ok ? 'ok' : 'FAIL'}: ${what}`);
};

const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'mocap-view-test-'));
const run = (args) => execFileSync(mocap, args, {encoding: 'utf8', maxBuffer: 1 << 28});

// The expectation, from `mocap fk` (the CLI's FK, not the page): world positions in glTF's axes,
// in metres when the file's unit is known.
const plain = JSON.parse(run(['fk', bvh, '--frames', '0']));
const frameCount = plain.frame_count;
const frames = [Math.floor(frameCount / 5), Math.floor(frameCount / 2), Math.floor(4 * frameCount / 5)];
const unitKnown = plain.meters_per_unit !== null;
const fk = JSON.parse(run(['fk', bvh, '--frames', frames.join(','), '--out-up', 'y', '--out-forward', 'z',
                           '--out-handedness', 'right', ...(unitKnown ? ['--out-units', 'm'] : [])]));
const page = path.join(dir, 'walk.html');
run(['view', bvh, '-o', page]);
const pageBytes = fs.statSync(page).size;

// The motion's extent over the three frames: the tolerance's scale.
const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
for (const row of fk.positions) {
  for (const p of row) for (let a = 0; a < 3; ++a) { lo[a] = Math.min(lo[a], p[a]); hi[a] = Math.max(hi[a], p[a]); }
}
const extent = Math.max(...hi.map((h, a) => h - lo[a]));
const tolerance = 1e-4 * extent;

const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'mocap-view-chromium-'));
const browser = await puppeteer.launch({
  executablePath: '/usr/bin/chromium',
  headless: true,
  timeout: 120000,  // ctest runs it beside other tests on a loaded machine
  protocolTimeout: 180000,
  args: ['--headless=new', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
         '--disable-background-networking', '--disable-component-update', '--disable-sync',
         // WebGL on the CPU (SwiftShader) without a GPU: chromium asks for this opt-in (the
         // page is our own), and will stop falling back to it without.
         '--enable-unsafe-swiftshader', `--user-data-dir=${profile}`],
});
const problems = [];
try {
  const tab = await browser.newPage();
  await tab.setViewport({width: 1000, height: 700, deviceScaleFactor: 1});
  tab.on('console', (message) => { if (message.type() === 'error') problems.push(`console error: ${message.text()}`); });
  tab.on('pageerror', (error) => problems.push(`page error: ${error.message}`));
  // Self-contained: the page itself is the only request it may make.
  let url = 'file://' + page;
  await tab.setRequestInterception(true);
  tab.on('request', (request) => {
    if (request.url() === url) {
      request.continue();
    } else {
      problems.push(`request: ${request.url()}`);
      request.abort();
    }
  });
  const t0 = performance.now();
  await tab.goto(url);
  await tab.waitForSelector('body[data-ready="true"]', {timeout: 60000});
  const loadMs = performance.now() - t0;
  const readyMs = await tab.evaluate(() => mocapView.readyMs);

  const state = await tab.evaluate(() => ({frameCount: mocapView.frameCount, unit: mocapView.unit,
                                           names: mocapView.names(), motions: mocapView.motionCount}));
  check(state.frameCount === frameCount, `page has ${state.frameCount} frames, fk ${frameCount}`);
  check(JSON.stringify(state.names) === JSON.stringify(fk.joints), `page has fk's ${fk.joints.length} joints in order`);
  check(state.motions === 1, 'one motion');
  check(unitKnown ? state.unit === 'm' : state.unit.startsWith('as written'), `unit '${state.unit}'`);

  // Pixels of the bones (blue) and joints (red) in a screenshot, by position.
  const skeletonPixels = (png) => {
    const marks = new Uint8Array(png.width * png.height);
    for (let i = 0; i < marks.length; ++i) {
      const r = png.data[4 * i], g = png.data[4 * i + 1], b = png.data[4 * i + 2];
      marks[i] = (b > r + 60 && b > g + 40) ? 1 : (r > g + 60 && r > b + 60) ? 2 : 0;
    }
    return marks;
  };
  const shots = [];
  for (let k = 0; k < frames.length; ++k) {
    const f = frames[k];
    const shown = await tab.evaluate((i) => mocapView.setFrame(i), f);
    const got = await tab.evaluate(() => ({frame: mocapView.fileFrame, time: mocapView.time,
                                          text: document.getElementById('frame-text').textContent,
                                          joints: mocapView.names().map((_, j) => mocapView.jointWorld(j)),
                                          screen: mocapView.names().map((_, j) => mocapView.jointScreen(j))}));
    check(shown === f && got.frame === f, `setFrame(${f}) shows frame ${got.frame}`);
    check(Math.abs(got.time - fk.times[k]) < 1e-9 && got.text.includes(`frame ${f} `) &&
          got.text.includes(fk.times[k].toFixed(3)), `frame ${f}: text '${got.text}'`);
    let worst = 0;
    got.joints.forEach((p, j) => {
      for (let a = 0; a < 3; ++a) worst = Math.max(worst, Math.abs(p[a] - fk.positions[k][j][a]));
    });
    check(worst <= tolerance, `frame ${f}: joints drawn at fk's positions (worst ${worst.toExponential(2)}, ` +
                              `tolerance ${tolerance.toExponential(2)})`);
    const png = PNG.sync.read(Buffer.from(await tab.screenshot({type: 'png'})));
    const marks = skeletonPixels(png);
    let bone = 0, joint = 0;
    for (const m of marks) { bone += m === 1; joint += m === 2; }
    // Every joint's sphere is drawn (red) within 3 pixels of where the page projects it.
    const near = (x, y) => {
      for (let dy = -3; dy <= 3; ++dy) {
        for (let dx = -3; dx <= 3; ++dx) {
          const px = Math.round(x) + dx, py = Math.round(y) + dy;
          if (px >= 0 && py >= 0 && px < png.width && py < png.height && marks[py * png.width + px] === 2) return true;
        }
      }
      return false;
    };
    const missing = got.screen.filter(([x, y]) => !near(x, y)).length;
    check(bone > 200 && joint > 100, `frame ${f}: ${bone} bone and ${joint} joint pixels`);
    check(missing === 0, `frame ${f}: every joint drawn where projected (${missing} missing)`);
    shots.push({marks, screen: got.screen});
  }
  for (let k = 1; k < shots.length; ++k) {
    let changed = 0;
    for (let i = 0; i < shots[k].marks.length; ++i) changed += shots[k].marks[i] !== shots[k - 1].marks[i];
    check(changed > 200, `frames ${frames[k - 1]} -> ${frames[k]}: ${changed} skeleton pixels changed`);
  }

  // Hover: the joint farthest on screen from every other shows its name in the tooltip.
  const last = shots[shots.length - 1].screen;
  let loneliest = 0, best = -1;
  last.forEach(([x, y], j) => {
    const d = Math.min(...last.map(([u, v], i) => (i === j ? Infinity : Math.hypot(u - x, v - y))));
    if (d > best) { best = d; loneliest = j; }
  });
  await tab.mouse.move(last[loneliest][0], last[loneliest][1]);
  const tip = await tab.evaluate(() => mocapView.tooltip());
  check(tip === fk.joints[loneliest], `hover on joint ${loneliest}: tooltip '${tip}'`);

  // Play advances the frame; pause stops it.
  await tab.evaluate(() => mocapView.setFrame(0));
  await tab.click('#play');
  await new Promise((resolve) => setTimeout(resolve, 500));
  const playing = await tab.evaluate(() => ({playing: mocapView.playing, frame: mocapView.frame}));
  await tab.click('#play');
  const paused = await tab.evaluate(() => mocapView.frame);
  await new Promise((resolve) => setTimeout(resolve, 200));
  const still = await tab.evaluate(() => ({playing: mocapView.playing, frame: mocapView.frame}));
  check(playing.playing && playing.frame > 0, `playing: frame ${playing.frame} after 0.5 s`);
  check(!still.playing && still.frame === paused, 'paused: the frame stays');

  // Side by side: the walk converted to a 30 fps glTF, to the right of the original; each drawn
  // where fk puts it (the second shifted by the page's offset), labelled, in its own colours.
  const glb = path.join(dir, 'walk30.glb'), twoPage = path.join(dir, 'two.html');
  run(['convert', bvh, glb, '--fps', '30']);
  run(['view', bvh, glb, '--frames', '0,120,480', '-o', twoPage]);
  const fk30 = JSON.parse(run(['fk', glb, '--frames', '0,30,120', '--out-up', 'y', '--out-forward', 'z',
                               '--out-handedness', 'right']));
  url = 'file://' + twoPage;
  await tab.goto(url);
  await tab.waitForSelector('body[data-ready="true"]', {timeout: 60000});
  const two = await tab.evaluate(() => ({count: mocapView.motionCount, offset: mocapView.offset(1)}));
  check(two.count === 2 && two.offset > 0, `two motions, the second shifted by ${two.offset}`);
  let worstTwo = 0;
  for (let k = 0; k < 3; ++k) {
    const joints = await tab.evaluate((i) => {
      mocapView.setFrame(i);
      return mocapView.names(1).map((_, j) => mocapView.jointWorld(j, 1));
    }, k);
    joints.forEach((p, j) => {
      const q = fk30.positions[k][j];
      worstTwo = Math.max(worstTwo, Math.abs(p[0] - two.offset - q[0]), Math.abs(p[1] - q[1]), Math.abs(p[2] - q[2]));
    });
  }
  const extent30 = Math.max(...[0, 1, 2].map((a) => Math.max(...fk30.positions.flat().map((p) => p[a])) -
                                                     Math.min(...fk30.positions.flat().map((p) => p[a]))));
  check(worstTwo <= 1e-4 * extent30, `second motion drawn at fk's positions of its frames 0, 30, 120 (worst ` +
                                     `${worstTwo.toExponential(2)})`);
  const labels = await tab.evaluate(() => [...document.querySelectorAll('.label')].map((d) => d.textContent));
  check(labels.length === 2 && labels[0].includes(path.basename(bvh)) && labels[1] === 'walk30.glb  frame 120',
        `labels ${JSON.stringify(labels)}`);
  const pair = PNG.sync.read(Buffer.from(await tab.screenshot({type: 'png'})));
  let green = 0;
  for (let i = 0; i < pair.width * pair.height; ++i) {
    const r = pair.data[4 * i], g = pair.data[4 * i + 1], b = pair.data[4 * i + 2];
    green += g > r + 50 && g > b + 30;
  }
  check(green > 100, `the second motion's green bones: ${green} pixels`);

  // The skinned mesh: CesiumMan driven by its own walk, its body in the mesh's colour (a light
  // warm grey, shaded) over much of the figure, changing as it walks.
  const meshPage = path.join(dir, 'mesh.html');
  run(['view', cesium, '--mesh', cesium, '-o', meshPage]);
  url = 'file://' + meshPage;
  await tab.goto(url);
  await tab.waitForSelector('body[data-ready="true"]', {timeout: 60000});
  const meshMarks = [];
  for (const f of [0, 24]) {
    await tab.evaluate((i) => mocapView.setFrame(i), f);
    const png = PNG.sync.read(Buffer.from(await tab.screenshot({type: 'png'})));
    const marks = new Uint8Array(png.width * png.height);
    for (let i = 0; i < marks.length; ++i) {
      const r = png.data[4 * i], g = png.data[4 * i + 1], b = png.data[4 * i + 2];
      // Warm grey, not the background (243, 243, 241), the grid (grey) or the orange joints.
      marks[i] = r > b + 12 && r - b < 70 && r >= g && g > b && r < 235;
    }
    meshMarks.push(marks);
  }
  const body = meshMarks.map((m) => m.reduce((a, v) => a + v, 0));
  let moved = 0;
  for (let i = 0; i < meshMarks[0].length; ++i) moved += meshMarks[0][i] !== meshMarks[1][i];
  check(body[0] > 5000 && body[1] > 5000 && moved > 500,
        `mesh: ${body[0]} and ${body[1]} body pixels at frames 0 and 24, ${moved} changed`);

  check(problems.length === 0, `no console errors, page errors or requests${problems.length ? ': ' + problems.join('; ') : ''}`);
  console.log(`measured: page ${pageBytes} bytes for ${frameCount} frames of ${fk.joints.length} joints; ` +
              `loaded and first frame drawn in ${loadMs.toFixed(0)} ms (${readyMs.toFixed(0)} ms after navigation start)`);
} finally {
  await browser.close();
  fs.rmSync(profile, {recursive: true, force: true});
  fs.rmSync(dir, {recursive: true, force: true});
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
