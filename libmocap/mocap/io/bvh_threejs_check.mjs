// Loads every NAME.bvh in a folder with three.js's BVHLoader (an independent, widely used
// importer) and checks it against NAME.json written beside it by our writer: joint count (end
// sites included), frame count, frame time, and world joint positions on a few frames.
// Usage: node bvh_threejs_check.mjs NPM_PREFIX DIR      (exit 0 = all match, 1 = a mismatch)
import { readFileSync, readdirSync } from 'fs';
import { join } from 'path';
import { pathToFileURL } from 'url';

const [npmPrefix, dir] = process.argv.slice(2);
const three = join(npmPrefix, 'node_modules', 'three');
const { BVHLoader } = await import(pathToFileURL(join(three, 'examples/jsm/loaders/BVHLoader.js')));
const THREE = await import(pathToFileURL(join(three, 'build/three.module.js')));

let failures = 0;
const fail = (message) => { console.error('FAIL ' + message); failures++; };
const names = readdirSync(dir).filter((f) => f.endsWith('.json')).map((f) => f.slice(0, -5));
if (names.length === 0) fail('no test files in ' + dir);
for (const name of names) {
  const expected = JSON.parse(readFileSync(join(dir, name + '.json'), 'utf8'));
  const text = readFileSync(join(dir, name + '.bvh'), 'utf8');
  const errors = [];
  const consoleError = console.error;
  console.error = (...args) => errors.push(args.join(' '));  // the loader reports problems here
  let result;
  try {
    result = new BVHLoader().parse(text);
  } finally {
    console.error = consoleError;
  }
  if (errors.length > 0) { fail(`${name}: BVHLoader: ${errors[0]}`); continue; }
  const bones = result.skeleton.bones;
  if (bones.length !== expected.joints) fail(`${name}: ${bones.length} bones, expected ${expected.joints}`);
  const frames = result.clip.tracks.length > 0 ? result.clip.tracks[0].times.length : 0;
  if (frames !== expected.frames) fail(`${name}: ${frames} frames, expected ${expected.frames}`);
  if (bones.length !== expected.joints || frames !== expected.frames) continue;

  const root = bones[0];
  const mixer = new THREE.AnimationMixer(root);
  const action = mixer.clipAction(result.clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  let extent = 1e-9;
  for (const check of expected.checks) {
    for (const p of check.positions) extent = Math.max(extent, Math.abs(p[0]), Math.abs(p[1]), Math.abs(p[2]));
  }
  let worst = 0;
  const position = new THREE.Vector3();
  for (const check of expected.checks) {
    mixer.setTime(check.frame * expected.frame_time);
    root.updateMatrixWorld(true);
    check.positions.forEach((p, j) => {
      bones[j].getWorldPosition(position);
      worst = Math.max(worst, Math.hypot(position.x - p[0], position.y - p[1], position.z - p[2]));
    });
  }
  // three.js keeps float32 keyframes: allow 1e-4 of the skeleton's extent.
  if (worst > 1e-4 * extent) fail(`${name}: joint positions differ by ${worst} (extent ${extent})`);
  console.log(`${name}: ${bones.length} bones, ${frames} frames, worst position error ${worst.toExponential(2)} (extent ${extent.toFixed(2)})`);
}
process.exit(failures > 0 ? 1 : 0);
