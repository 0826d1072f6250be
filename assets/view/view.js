// hoverplan's plan viewer: the mesh, the roadmap, the pre-path, the refined path and the flown
// trajectory (the plan's controls re-simulated at 1 ms, sampled every 10 ms) coloured by speed,
// with a time slider moving the vehicle. Everything it shows is embedded in the page.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

const data = JSON.parse(document.getElementById("plan-data").textContent);

function floats(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return new Float32Array(bytes.buffer);
}

const container = document.getElementById("view");
// preserveDrawingBuffer keeps the last frame readable, so the page can check it drew something.
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.setClearColor(0xf4f5f7);
container.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.add(new THREE.AmbientLight(0xffffff, 0.9));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(0.4, -0.6, 1.0);
scene.add(sun);

// The mesh: semi-transparent faces, optional wireframe of feature edges.
const meshPos = floats(data.mesh.positions);
const geom = new THREE.BufferGeometry();
geom.setAttribute("position", new THREE.BufferAttribute(meshPos, 3));
geom.computeVertexNormals();
geom.computeBoundingBox();
const meshObj = new THREE.Mesh(geom, new THREE.MeshLambertMaterial({
  color: 0x9aa5b1, transparent: true, opacity: 0.35, side: THREE.DoubleSide, depthWrite: false,
}));
scene.add(meshObj);
const wire = new THREE.LineSegments(new THREE.EdgesGeometry(geom, 20),
  new THREE.LineBasicMaterial({ color: 0x3b4450, transparent: true, opacity: 0.6 }));
wire.visible = false;
scene.add(wire);

function polyline(points, color, width) {
  const g = new THREE.BufferGeometry().setFromPoints(points.map((p) => new THREE.Vector3(p[0], p[1], p[2])));
  return new THREE.Line(g, new THREE.LineBasicMaterial({ color, linewidth: width }));
}

// The roadmap: nodes as points, checked-free edges darker than the never-checked lazy ones.
const roadmap = new THREE.Group();
if (data.roadmap) {
  const nodes = data.roadmap.nodes;
  const ng = new THREE.BufferGeometry();
  ng.setAttribute("position", new THREE.BufferAttribute(new Float32Array(nodes), 3));
  roadmap.add(new THREE.Points(ng, new THREE.PointsMaterial({ color: 0x1f5fbf, size: 4, sizeAttenuation: false })));
  const edges = (list, color, opacity) => {
    const pos = new Float32Array(list.length * 3);
    for (let i = 0; i < list.length; i++) for (let k = 0; k < 3; k++) pos[3 * i + k] = nodes[3 * list[i] + k];
    const eg = new THREE.BufferGeometry();
    eg.setAttribute("position", new THREE.BufferAttribute(pos, 3));
    return new THREE.LineSegments(eg, new THREE.LineBasicMaterial({ color, transparent: true, opacity }));
  };
  roadmap.add(edges(data.roadmap.edges, 0x1f5fbf, 0.45));
  roadmap.add(edges(data.roadmap.unchecked_edges, 0x7f9fcf, 0.15));
  document.getElementById("roadmap-count").textContent =
    `(${nodes.length / 3} nodes, ${data.roadmap.edges.length / 2} checked edges)`;
} else {
  document.getElementById("show-roadmap").disabled = true;
  document.getElementById("roadmap-count").textContent = "(not in this plan file)";
}
roadmap.visible = false;
scene.add(roadmap);

const prepath = polyline(data.prepath, 0xff8c00, 2);
const refined = polyline(data.refined_path, 0x8a2be2, 2);
scene.add(prepath, refined);

// The flown trajectory, blue (slow) to red (fast).
const flown = floats(data.flown.samples); // per sample: x y z speed theta phi psi
const nSamples = flown.length / 7;
const fpos = new Float32Array(nSamples * 3), fcol = new Float32Array(nSamples * 3);
const vmax = Math.max(data.flown.max_speed, 1e-6);
const c = new THREE.Color();
for (let i = 0; i < nSamples; i++) {
  for (let k = 0; k < 3; k++) fpos[3 * i + k] = flown[7 * i + k];
  c.setHSL((1 - flown[7 * i + 3] / vmax) * 0.66, 0.9, 0.48);
  fcol.set([c.r, c.g, c.b], 3 * i);
}
// A tube rather than a line: WebGL draws lines one pixel wide whatever linewidth says.
const stride = Math.max(1, Math.floor(nSamples / 3000));
const tubePts = [];
for (let i = 0; i < nSamples; i += stride) tubePts.push(new THREE.Vector3(fpos[3 * i], fpos[3 * i + 1], fpos[3 * i + 2]));
const radial = 6, segments = Math.max(1, tubePts.length - 1);
const tube = new THREE.TubeGeometry(new THREE.CatmullRomCurve3(tubePts), segments, data.d_min * 0.06, radial, false);
const tcol = new Float32Array(tube.attributes.position.count * 3);
for (let i = 0; i <= segments; i++) {
  const k = Math.min(nSamples - 1, Math.round((i / segments) * (nSamples - 1)));
  for (let j = 0; j <= radial; j++) tcol.set(fcol.subarray(3 * k, 3 * k + 3), 3 * (i * (radial + 1) + j));
}
tube.setAttribute("color", new THREE.BufferAttribute(tcol, 3));
const flownObj = new THREE.Mesh(tube, new THREE.MeshLambertMaterial({ vertexColors: true }));
scene.add(flownObj);
document.getElementById("speed-lo").textContent = "0 m/s";
document.getElementById("speed-hi").textContent = `${vmax.toFixed(2)} m/s`;

// Start (green) and goal (red) markers, d_min in radius: the clearance the plan must keep.
const marker = (p, color) => {
  const m = new THREE.Mesh(new THREE.SphereGeometry(data.d_min, 24, 16),
    new THREE.MeshLambertMaterial({ color, transparent: true, opacity: 0.8 }));
  m.position.set(p[0], p[1], p[2]);
  return m;
};
scene.add(marker(data.start, 0x22aa44), marker(data.goal, 0xdd2222));

// The vehicle: four arms and a body, d_min across, attitude from theta (pitch), phi (roll), psi (yaw).
const vehicle = new THREE.Group();
const arm = data.d_min * 0.9;
const armMat = new THREE.MeshLambertMaterial({ color: 0x202020 });
for (const [x, y] of [[arm, 0], [-arm, 0], [0, arm], [0, -arm]]) {
  const rotor = new THREE.Mesh(new THREE.CylinderGeometry(arm * 0.35, arm * 0.35, arm * 0.06, 20),
    new THREE.MeshLambertMaterial({ color: x > 0 ? 0xd03030 : 0x404040 }));
  rotor.rotation.x = Math.PI / 2;
  rotor.position.set(x, y, 0.0);
  vehicle.add(rotor);
}
vehicle.add(new THREE.Mesh(new THREE.BoxGeometry(2 * arm, arm * 0.12, arm * 0.08), armMat));
vehicle.add(new THREE.Mesh(new THREE.BoxGeometry(arm * 0.12, 2 * arm, arm * 0.08), armMat));
vehicle.rotation.order = "ZYX";
scene.add(vehicle);

const slider = document.getElementById("slider");
const timeLabel = document.getElementById("time");
function place(fraction) {
  const i = Math.min(nSamples - 1, Math.round(fraction * (nSamples - 1)));
  const s = flown.subarray(7 * i, 7 * i + 7);
  vehicle.position.set(s[0], s[1], s[2]);
  vehicle.rotation.set(s[5], s[4], s[6]);
  timeLabel.textContent = `t = ${(i * data.flown.dt).toFixed(2)} s of ${data.final_time} s, ${s[3].toFixed(2)} m/s`;
}
slider.addEventListener("input", () => { place(slider.value / 1000); render(); });

// Camera: looking down at the whole mesh from the south-west, z up.
const box = geom.boundingBox;
const center = box.getCenter(new THREE.Vector3());
const size = box.getSize(new THREE.Vector3()).length();
const camera = new THREE.PerspectiveCamera(45, window.innerWidth / window.innerHeight, size / 1000, size * 10);
camera.up.set(0, 0, 1);
camera.position.copy(center).add(new THREE.Vector3(-0.35, -0.75, 0.75).multiplyScalar(size * 0.95));
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.copy(center);
controls.update();
controls.addEventListener("change", render);

function render() { renderer.render(scene, camera); }
window.addEventListener("resize", () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  render();
});

const toggles = { "show-mesh": meshObj, "show-wire": wire, "show-roadmap": roadmap, "show-prepath": prepath,
  "show-refined": refined, "show-flown": flownObj };
// The toggles can be preset from the address, e.g. view.html?roadmap=1&mesh=0.
const params = new URLSearchParams(window.location.search);
for (const [id, obj] of Object.entries(toggles)) {
  const box = document.getElementById(id);
  const preset = params.get(id.slice("show-".length));
  if (preset !== null && !box.disabled) box.checked = preset !== "0";
  obj.visible = box.checked;
  box.addEventListener("change", () => { obj.visible = box.checked; render(); });
}

let playing = false, last = 0;
const playButton = document.getElementById("play");
playButton.addEventListener("click", () => {
  playing = !playing;
  playButton.textContent = playing ? "pause" : "play";
  last = performance.now();
  if (playing) requestAnimationFrame(tick);
});
function tick(now) {
  if (!playing) return;
  const f = Number(slider.value) / 1000 + (now - last) / 1000 / data.final_time;
  last = now;
  slider.value = String(Math.round(Math.min(f, 1) * 1000));
  place(slider.value / 1000);
  render();
  if (f < 1) requestAnimationFrame(tick); else { playing = false; playButton.textContent = "play"; }
}

document.getElementById("title").textContent = `${data.name}: ${data.status}`;
document.getElementById("stats").textContent =
  `${data.mesh.triangles} triangles, d_min ${data.d_min} m, tf ${data.final_time} s, ` +
  `min flown clearance ${data.flown.min_clearance.toFixed(3)} m, flown ${data.flown.length.toFixed(2)} m`;
place(0.5);
slider.value = "500";
render();

// Self-check for tests: count the pixels that differ from the background colour.
const gl = renderer.getContext();
const px = new Uint8Array(gl.drawingBufferWidth * gl.drawingBufferHeight * 4);
gl.readPixels(0, 0, gl.drawingBufferWidth, gl.drawingBufferHeight, gl.RGBA, gl.UNSIGNED_BYTE, px);
let drawn = 0;
for (let i = 0; i < px.length; i += 4) {
  if (Math.abs(px[i] - 0xf4) + Math.abs(px[i + 1] - 0xf5) + Math.abs(px[i + 2] - 0xf7) > 12) drawn++;
}
const root = document.documentElement;
root.dataset.drawnPixels = String(drawn);
if (root.dataset.status !== "error") root.dataset.status = drawn > 0 ? "drawn" : "blank";
