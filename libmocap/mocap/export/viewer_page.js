// The script of mocap-view's page (export/viewer.cc embeds it, with the data as JSON in
// #mocap-data and three.js through the page's import map). World metres, +Y up.
import * as THREE from 'three';

const data = JSON.parse(document.getElementById('mocap-data').textContent);

function decode(base64, Type) {
  if (!base64) return null;
  const text = atob(base64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  return new Type(bytes.buffer);
}

const numFrames = data.frames.length;
const numJoints = data.joint_names.length;
const joints = decode(data.joints, Float32Array);  // frame x joint x 3
const parts = decode(data.parts, Float32Array);    // frame x 16 x (t, q)
const truth = decode(data.truth, Float32Array);    // frame x joint x 3, NaN where unknown

const canvas = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2127);
const camera = new THREE.PerspectiveCamera(50, 1, 0.05, 200);
scene.add(new THREE.HemisphereLight(0xffffff, 0x3a3f4a, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(2, 5, 3);
scene.add(sun);
const floor = new THREE.GridHelper(8, 16, 0x5a6070, 0x383d47);
scene.add(floor);

// The body: a skinned mesh whose 16 bones carry each part's world_from_rest transform (the rest
// pose has identity orientations, so the inverse bind matrices are identities).
let mesh = null;
const bones = [];
if (data.mesh) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(decode(data.mesh.positions, Float32Array), 3));
  geometry.setIndex(new THREE.BufferAttribute(decode(data.mesh.indices, Uint32Array), 1));
  geometry.setAttribute('skinIndex', new THREE.Uint16BufferAttribute(decode(data.mesh.skin_index, Uint16Array), 4));
  geometry.setAttribute('skinWeight', new THREE.BufferAttribute(decode(data.mesh.skin_weight, Float32Array), 4));
  geometry.computeVertexNormals();
  const material = new THREE.MeshStandardMaterial({ color: 0xd49a7c, roughness: 0.75, metalness: 0.0 });
  mesh = new THREE.SkinnedMesh(geometry, material);
  mesh.frustumCulled = false;
  for (let p = 0; p < 16; ++p) {
    bones.push(new THREE.Bone());
    mesh.add(bones[p]);
  }
  mesh.bind(new THREE.Skeleton(bones, bones.map(() => new THREE.Matrix4())), new THREE.Matrix4());
  scene.add(mesh);
}

// Skeletons: line segments between joints, and a sphere per joint (coloured by error with truth).
function makeLines(color, order) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(data.bones.length * 6), 3));
  const lines = new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color, depthTest: false }));
  lines.renderOrder = order;
  lines.frustumCulled = false;
  scene.add(lines);
  return lines;
}
const truthSkeleton = truth ? makeLines(0x9aa4b8, 2) : null;
const skeleton = makeLines(0xffd060, 3);  // drawn over the truth
const spheres = new THREE.InstancedMesh(new THREE.SphereGeometry(0.022, 12, 8),
                                        new THREE.MeshBasicMaterial({ depthTest: false }), numJoints);
spheres.renderOrder = 4;
spheres.frustumCulled = false;
scene.add(spheres);

// Cameras of the rig: frustums (OpenCV axes: x right, y down, z forward) 0.35 m deep, and names.
const cameraGroup = new THREE.Group();
scene.add(cameraGroup);
const cameraColors = [0x4fc3f7, 0xff8a65, 0xaed581, 0xba68c8, 0xfff176];
data.cameras.forEach((c, k) => {
  const m = c.world_from_camera;  // row-major 4x4
  const toWorld = (x, y, z) => new THREE.Vector3(m[0] * x + m[1] * y + m[2] * z + m[3],
                                                 m[4] * x + m[5] * y + m[6] * z + m[7],
                                                 m[8] * x + m[9] * y + m[10] * z + m[11]);
  const d = 0.35;
  const centre = toWorld(0, 0, 0);
  const corners = [[0, 0], [c.width, 0], [c.width, c.height], [0, c.height]].map(
      ([u, v]) => toWorld((u - c.cx) / c.fx * d, (v - c.cy) / c.fy * d, d));
  const points = [];
  for (let i = 0; i < 4; ++i) points.push(centre, corners[i], corners[i], corners[(i + 1) % 4]);
  const top = [(c.width / 2 - c.cx) / c.fx * d, -c.cy / c.fy * d];  // image up is -y
  points.push(toWorld(top[0], top[1], d), toWorld(top[0], top[1] - 0.08, d));
  const geometry = new THREE.BufferGeometry().setFromPoints(points);
  cameraGroup.add(new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: cameraColors[k % 5] })));
  const label = document.createElement('canvas');
  label.width = 256;
  label.height = 64;
  const g = label.getContext('2d');
  g.font = '36px sans-serif';
  g.fillStyle = '#' + cameraColors[k % 5].toString(16).padStart(6, '0');
  g.fillText(c.name, 8, 44);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(label), depthTest: false }));
  sprite.scale.set(0.36, 0.09, 1);
  sprite.position.copy(centre).add(new THREE.Vector3(0, 0.12, 0));
  cameraGroup.add(sprite);
});

// Per-joint error (mm) against the truth, per frame and mean.
const errors = truth ? new Float32Array(numFrames * numJoints) : null;
const meanErrors = new Array(numJoints).fill(NaN);
if (truth) {
  for (let j = 0; j < numJoints; ++j) {
    let sum = 0, count = 0;
    for (let f = 0; f < numFrames; ++f) {
      const i = 3 * (f * numJoints + j);
      const e = 1000 * Math.hypot(joints[i] - truth[i], joints[i + 1] - truth[i + 1], joints[i + 2] - truth[i + 2]);
      errors[f * numJoints + j] = e;
      if (!Number.isNaN(e)) { sum += e; ++count; }
    }
    meanErrors[j] = count ? sum / count : NaN;
  }
}
function errorColor(mm) {  // green at <= 20 mm to red at >= 100 mm
  const s = Math.min(1, Math.max(0, (mm - 20) / 80));
  return new THREE.Color().setHSL((1 - s) * 0.33, 0.9, 0.5);
}

// The panel.
const panel = document.getElementById('panel');
document.getElementById('title').textContent = data.title;
const playButton = document.getElementById('play');
const slider = document.getElementById('frame');
const label = document.getElementById('frame-label');
slider.max = String(Math.max(0, numFrames - 1));
const table = document.getElementById('errors');
if (truth) {
  let html = '<tr><th>joint</th><th>mean mm</th><th>now mm</th></tr>';
  data.joint_names.forEach((name, j) => {
    html += `<tr><td>${name}</td><td>${meanErrors[j].toFixed(1)}</td><td id="now-${j}"></td></tr>`;
  });
  table.innerHTML = html;
} else {
  table.style.display = 'none';
}
document.getElementById('info').textContent = data.summary;

let frame = 0;
let playing = false;
let clock = 0;  // frames as a fraction while playing
const position = (array, f, j) => new THREE.Vector3(array[3 * (f * numJoints + j)],
                                                    array[3 * (f * numJoints + j) + 1],
                                                    array[3 * (f * numJoints + j) + 2]);
function fillLines(lines, array, f) {
  const attribute = lines.geometry.attributes.position;
  data.bones.forEach(([a, b], k) => {
    const p = position(array, f, a), q = position(array, f, b);
    attribute.setXYZ(2 * k, p.x, p.y, p.z);
    attribute.setXYZ(2 * k + 1, q.x, q.y, q.z);
  });
  attribute.needsUpdate = true;
}
function setFrame(f) {
  frame = Math.max(0, Math.min(numFrames - 1, Math.round(f)));
  slider.value = String(frame);
  label.textContent = `frame ${data.frames[frame]}  ${(data.times[frame] - data.times[0]).toFixed(2)} s`;
  if (mesh && parts) {
    for (let p = 0; p < 16; ++p) {
      const o = 7 * (frame * 16 + p);
      bones[p].position.set(parts[o], parts[o + 1], parts[o + 2]);
      bones[p].quaternion.set(parts[o + 3], parts[o + 4], parts[o + 5], parts[o + 6]);
    }
  }
  fillLines(skeleton, joints, frame);
  if (truthSkeleton) fillLines(truthSkeleton, truth, frame);
  const matrix = new THREE.Matrix4();
  for (let j = 0; j < numJoints; ++j) {
    matrix.makeTranslation(position(joints, frame, j));
    spheres.setMatrixAt(j, matrix);
    const e = errors ? errors[frame * numJoints + j] : NaN;
    spheres.setColorAt(j, Number.isNaN(e) ? new THREE.Color(0xffb040) : errorColor(e));
    if (errors) document.getElementById(`now-${j}`).textContent = Number.isNaN(e) ? '-' : e.toFixed(1);
  }
  spheres.instanceMatrix.needsUpdate = true;
  if (spheres.instanceColor) spheres.instanceColor.needsUpdate = true;
}

// Orbit about the subject: drag to turn, wheel to zoom, starting in front of it at frame 0.
const index = (name) => data.joint_names.indexOf(name);
const target = position(joints, 0, Math.max(0, index('torso')));
target.y = Math.max(0.8, target.y - 0.15);
// Far enough back to see the rig's cameras too, a little to the subject's left and above.
let azimuth = 0.15, elevation = 0.3, radius = 3.6;
for (const c of data.cameras) {
  const m = c.world_from_camera;
  radius = Math.max(radius, 2.0 * Math.hypot(m[3] - target.x, m[11] - target.z));
}
const lh = index('left_hip'), rh = index('right_hip');
if (lh >= 0 && rh >= 0) {
  const left = position(joints, 0, lh).sub(position(joints, 0, rh));
  const forward = new THREE.Vector3().crossVectors(left, new THREE.Vector3(0, 1, 0));
  azimuth = Math.atan2(forward.x, forward.z) + 0.15;
}
function placeCamera() {
  camera.position.set(target.x + radius * Math.cos(elevation) * Math.sin(azimuth),
                      target.y + radius * Math.sin(elevation),
                      target.z + radius * Math.cos(elevation) * Math.cos(azimuth));
  camera.lookAt(target);
}
let drag = null;
canvas.addEventListener('pointerdown', (e) => { drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
canvas.addEventListener('pointerup', () => { drag = null; });
canvas.addEventListener('pointermove', (e) => {
  if (!drag) return;
  azimuth -= 0.01 * (e.clientX - drag[0]);
  elevation = Math.max(-1.4, Math.min(1.4, elevation + 0.01 * (e.clientY - drag[1])));
  drag = [e.clientX, e.clientY];
});
canvas.addEventListener('wheel', (e) => {
  radius = Math.max(0.5, Math.min(30, radius * Math.exp(0.001 * e.deltaY)));
  e.preventDefault();
}, { passive: false });

function setPlaying(on) {
  playing = on && numFrames > 1;
  playButton.textContent = playing ? 'pause' : 'play';
  clock = frame;
}
playButton.addEventListener('click', () => setPlaying(!playing));
slider.addEventListener('input', () => { setPlaying(false); setFrame(Number(slider.value)); });
window.addEventListener('keydown', (e) => {
  if (e.key === ' ') { setPlaying(!playing); e.preventDefault(); }
  if (e.key === 'ArrowRight') { setPlaying(false); setFrame(frame + 1); }
  if (e.key === 'ArrowLeft') { setPlaying(false); setFrame(frame - 1); }
});
const toggles = { body: mesh, skeleton, truth: truthSkeleton, cameras: cameraGroup, floor };
for (const [name, object] of Object.entries(toggles)) {
  const box = document.getElementById(`show-${name}`);
  if (!object) { box.parentElement.style.display = 'none'; continue; }
  box.addEventListener('change', () => {
    object.visible = box.checked;
    if (name === 'skeleton') spheres.visible = box.checked;
  });
}

function resize() {
  const width = window.innerWidth, height = window.innerHeight;
  renderer.setSize(width, height, false);
  camera.aspect = width / Math.max(1, height);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();
setFrame(0);
let last = performance.now();
function tick(now) {
  const dt = Math.min(0.25, (now - last) / 1000);
  last = now;
  if (playing) {
    clock += dt * data.fps;
    if (clock > numFrames - 1) clock = 0;
    setFrame(clock);
  }
  placeCamera();
  renderer.render(scene, camera);
  requestAnimationFrame(tick);
}
requestAnimationFrame(tick);

// For scripted use (the screenshot test): set a frame, show or hide layers, render now.
window.mocapViewer = {
  frames: numFrames,
  hasMesh: mesh !== null,
  cameras: data.cameras.length,
  hasTruth: truth !== null,
  setFrame: (f) => { setPlaying(false); setFrame(f); },
  show: (layers) => {
    for (const [name, on] of Object.entries(layers)) {
      if (toggles[name]) toggles[name].visible = on;
      if (name === 'skeleton') spheres.visible = on;
    }
  },
  render: () => { placeCamera(); renderer.render(scene, camera); },
  ready: true,
};
panel.dataset.ready = 'true';
