// Checks glTF files from mocap-export with two independent readers:
//  1. the Khronos glTF validator (npm gltf-validator): 0 errors (warnings are listed);
//  2. three.js's GLTFLoader (npm three): one skinned mesh with JOINTS bones, an animation of the
//     expected duration, and at every frame the bones' world positions equal to the result's
//     joints.csv (the joints that sit at a part's joint centre), within float32 precision.
// Usage: node gltf_check.mjs NPM_PREFIX JOINTS_CSV JOINTS FILE.gltf|FILE.glb...
// Exit 0 when every check holds, 1 otherwise.
import { readFileSync } from 'fs';
import { createRequire } from 'module';
import { basename, dirname, join } from 'path';
import { pathToFileURL } from 'url';

const [npmPrefix, jointsCsv, jointCountText, ...files] = process.argv.slice(2);
const require = createRequire(join(npmPrefix, 'node_modules', 'noop.js'));
const validator = require('gltf-validator');
const three = join(npmPrefix, 'node_modules', 'three');
const THREE = await import(pathToFileURL(join(three, 'build/three.module.js')));
const { GLTFLoader } = await import(pathToFileURL(join(three, 'examples/jsm/loaders/GLTFLoader.js')));

// three's FileLoader (used for the data URI of a .gltf's buffer) reports progress with the
// browser's ProgressEvent, which node lacks.
if (typeof globalThis.ProgressEvent === 'undefined') {
  globalThis.ProgressEvent = class extends Event {
    constructor(type, init = {}) { super(type); Object.assign(this, init); }
  };
}

let failures = 0;
const fail = (message) => { console.error('FAIL ' + message); failures++; };

// joints.csv of the result (a "# ..." line would be skipped, though a result has none).
const rows = readFileSync(jointsCsv, 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
const header = rows[0].split(',');
const col = (name) => header.indexOf(name);
const frames = new Map();  // frame -> {time, joints: {name: [x, y, z]}}
for (const line of rows.slice(1)) {
  const f = line.split(',');
  const frame = Number(f[col('frame')]);
  if (!frames.has(frame)) frames.set(frame, { time: Number(f[col('time')]), joints: {} });
  frames.get(frame).joints[f[col('joint')]] = [col('x'), col('y'), col('z')].map((c) => Number(f[c]));
}
const times = [...frames.values()].map((v) => v.time);
const expectedDuration = times[times.length - 1] - times[0];
// Evaluation joints at a part's joint centre = that part's bone origin.
const boneOf = {
  neck: 'head', torso: 'chest',
  left_shoulder: 'left_upper_arm', right_shoulder: 'right_upper_arm',
  left_elbow: 'left_forearm', right_elbow: 'right_forearm',
  left_wrist: 'left_hand', right_wrist: 'right_hand',
  left_hip: 'left_thigh', right_hip: 'right_thigh',
  left_knee: 'left_shank', right_knee: 'right_shank',
  left_ankle: 'left_foot', right_ankle: 'right_foot',
};

for (const file of files) {
  const name = basename(file);
  const bytes = new Uint8Array(readFileSync(file));
  // 1. Khronos validator.
  const report = await validator.validateBytes(bytes, {
    uri: name,
    maxIssues: 100,
    externalResourceFunction: (uri) =>
      Promise.resolve(new Uint8Array(readFileSync(join(dirname(file), decodeURIComponent(uri))))),
  });
  const issues = report.issues;
  console.log(`${name}: validator ${report.validatorVersion}: ${issues.numErrors} errors, ` +
              `${issues.numWarnings} warnings, ${issues.numInfos} infos, ${issues.numHints} hints`);
  for (const m of issues.messages) {
    if (m.severity <= 1) console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code}: ${m.message} (${m.pointer || ''})`);
  }
  if (issues.numErrors !== 0) fail(`${name}: the validator found ${issues.numErrors} errors`);
  if (report.info && report.info.generator !== 'libmocap mocap-export') {
    fail(`${name}: asset.generator is '${report.info.generator}'`);
  }

  // 2. three.js. A .gltf's .bin is inlined as a data URI (node's fetch has no file: URLs).
  let data = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  if (name.endsWith('.gltf')) {
    const json = JSON.parse(readFileSync(file, 'utf8'));
    for (const buffer of json.buffers) {
      const bin = readFileSync(join(dirname(file), buffer.uri));
      buffer.uri = 'data:application/octet-stream;base64,' + bin.toString('base64');
    }
    data = JSON.stringify(json);
  }
  const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(data, '', resolve, reject))
      .catch((error) => { fail(`${name}: GLTFLoader: ${error}`); return null; });
  if (!gltf) continue;
  const meshes = [];
  gltf.scene.traverse((o) => { if (o.isSkinnedMesh) meshes.push(o); });
  if (meshes.length !== 1) { fail(`${name}: ${meshes.length} skinned meshes, expected 1`); continue; }
  const bones = meshes[0].skeleton.bones;
  if (bones.length !== Number(jointCountText)) fail(`${name}: ${bones.length} joints, expected ${jointCountText}`);
  if (gltf.animations.length !== 1) { fail(`${name}: ${gltf.animations.length} animations`); continue; }
  const clip = gltf.animations[0];
  if (Math.abs(clip.duration - expectedDuration) > 1e-4) {
    fail(`${name}: animation lasts ${clip.duration} s, expected ${expectedDuration} s`);
  }
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  const byName = new Map(bones.map((b) => [b.name, b]));
  let worst = 0;
  const p = new THREE.Vector3();
  for (const { time, joints } of frames.values()) {
    mixer.setTime(time - times[0]);
    gltf.scene.updateMatrixWorld(true);
    for (const [joint, bone] of Object.entries(boneOf)) {
      if (!joints[joint] || !byName.has(bone)) continue;
      byName.get(bone).getWorldPosition(p);
      worst = Math.max(worst, Math.hypot(p.x - joints[joint][0], p.y - joints[joint][1], p.z - joints[joint][2]));
    }
  }
  if (!(worst < 1e-4)) fail(`${name}: bone positions differ from joints.csv by ${worst} m`);
  console.log(`${name}: three.js r${THREE.REVISION}: ${bones.length} joints, ${clip.tracks.length} tracks, ` +
              `${clip.duration.toFixed(4)} s, bones vs joints.csv worst ${worst.toExponential(2)} m over ${frames.size} frames`);
}
process.exit(failures > 0 ? 1 : 0);
