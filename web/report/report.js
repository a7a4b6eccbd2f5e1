// helitrack's flight report page (docs/report.md): a three.js replay and uPlot time plots of one run, linked by the
// replay's time. Runs as an ES module after `THREE` is imported; the data are the JSON of #helitrack-data, written by
// `helitrack report` (src/io/run_report.cpp). Nothing is fetched.
// Frames: the data are North-East-Down (NED); the scene is three.js's y-up frame with X = east, Y = up = -z,
// Z = south = -north, so that altitude is up.
const D = JSON.parse(document.getElementById("helitrack-data").textContent);
const R = D.replay;
const n = R.t.length;
const tFirst = R.t[0];
const tLast = R.t[n - 1];
const hasEstimate = Array.isArray(R.x_est);
const hasWind = Array.isArray(R.wind_x);

const COLORS = { truth: "#1f6feb", reference: "#2da44e", estimate: "#d97706", sigma: "#f3c48b", error: "#8250df",
  input: "#1f6feb" };

function sceneOf(x, y, z) { return new THREE.Vector3(y, -z, -x); }

// ---- time: the frame at or before t, and the fraction to the next one ----
function frameAt(t) {
  if (!(t > tFirst)) return [0, 0];
  if (t >= tLast) return [n - 1, 0];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (R.t[mid] <= t) lo = mid; else hi = mid;
  }
  const span = R.t[hi] - R.t[lo];
  return [lo, span > 0 ? (t - R.t[lo]) / span : 0];
}
function lerp(col, i, f) {
  const a = col[i];
  const b = col[Math.min(i + 1, n - 1)];
  return a + (b - a) * f;
}
function lerpAngle(col, i, f) {
  const a = col[i];
  let d = col[Math.min(i + 1, n - 1)] - a;
  while (d > Math.PI) d -= 2 * Math.PI;
  while (d < -Math.PI) d += 2 * Math.PI;
  return a + d * f;
}

// ---- the scene ----
const sceneDiv = document.getElementById("scene");
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setSize(sceneDiv.clientWidth, sceneDiv.clientHeight);
sceneDiv.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xe9edf2);
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.4);
sun.position.set(5, 12, 4);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(50, sceneDiv.clientWidth / sceneDiv.clientHeight, 0.05, 5000);

function lineOf(xs, ys, zs, material) {
  const positions = new Float32Array(3 * n);
  for (let i = 0; i < n; ++i) {
    const p = sceneOf(xs[i], ys[i], zs[i]);
    positions[3 * i] = p.x; positions[3 * i + 1] = p.y; positions[3 * i + 2] = p.z;
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.BufferAttribute(positions, 3));
  const line = new THREE.Line(geometry, material);
  if (material.isLineDashedMaterial) line.computeLineDistances();
  scene.add(line);
  return line;
}
// Few material kinds: each is a shader program, and compiling them is most of the first frame's time on a software
// renderer (SwiftShader in headless Chromium). So the reference is solid, the flown path's future a light colour.
lineOf(R.x_ref, R.y_ref, R.z_ref, new THREE.LineBasicMaterial({ color: COLORS.reference }));
lineOf(R.x, R.y, R.z, new THREE.LineBasicMaterial({ color: 0xb5c9ea }));
const flownSoFar = lineOf(R.x, R.y, R.z, new THREE.LineBasicMaterial({ color: COLORS.truth }));
if (hasEstimate) lineOf(R.x_est, R.y_est, R.z_est, new THREE.LineBasicMaterial({ color: COLORS.estimate }));

// Bounds of the paths, for the grid and the orbit camera.
const box = new THREE.Box3();
for (let i = 0; i < n; ++i) {
  box.expandByPoint(sceneOf(R.x[i], R.y[i], R.z[i]));
  box.expandByPoint(sceneOf(R.x_ref[i], R.y_ref[i], R.z_ref[i]));
}
box.expandByPoint(new THREE.Vector3(box.min.x, 0, box.min.z));  // the ground, z = 0
const center = box.getCenter(new THREE.Vector3());
const size = box.getSize(new THREE.Vector3());
const gridSize = Math.max(4, Math.ceil(Math.max(size.x, size.z) * 1.5));
{  // the ground grid at z = 0, 1 m squares (GridHelper's per-vertex colours would be one more shader program)
  const half = gridSize / 2;
  const points = [];
  for (let k = -half; k <= half; k += 1) {
    points.push(new THREE.Vector3(k, 0, -half), new THREE.Vector3(k, 0, half));
    points.push(new THREE.Vector3(-half, 0, k), new THREE.Vector3(half, 0, k));
  }
  const grid = new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(points),
    new THREE.LineBasicMaterial({ color: 0xc3ccd6 }));
  grid.position.set(Math.round(center.x), 0, Math.round(center.z));
  scene.add(grid);
}

// North (red), east (green) and up (dark) at the origin of NED, on the ground.
for (const [dir, color] of [[sceneOf(1, 0, 0), "#c0392b"], [sceneOf(0, 1, 0), "#27ae60"], [sceneOf(0, 0, -1), "#2c3e50"]]) {
  scene.add(new THREE.ArrowHelper(dir, new THREE.Vector3(0, 0, 0), 1.2, new THREE.Color(color), 0.25, 0.12));
}

// The helicopter, built in the body frame as the scene sees it: nose -Z, right +X, up +Y (body x, y, -z).
const vehicle = new THREE.Group();
scene.add(vehicle);
const bodyFromNed = (x, y, z) => new THREE.Vector3(y, -z, -x);
{
  const hull = new THREE.MeshLambertMaterial({ color: 0xd35400 });
  const dark = new THREE.MeshLambertMaterial({ color: 0x2c3e50 });
  const fuselage = new THREE.Mesh(new THREE.SphereGeometry(0.5, 24, 16), hull);
  fuselage.scale.set(0.32, 0.38, 1.0);
  vehicle.add(fuselage);
  const nose = new THREE.Mesh(new THREE.ConeGeometry(0.09, 0.28, 12), dark);
  nose.rotation.x = -Math.PI / 2;  // the cone's tip (+Y) to -Z: the nose
  nose.position.set(0, 0, -0.56);
  vehicle.add(nose);
  const tail = D.vehicle.tail_rotor_hub_m;
  const tailHub = bodyFromNed(tail[0], tail[1], tail[2]);
  const boomLength = tailHub.length();
  const boom = new THREE.Mesh(new THREE.CylinderGeometry(0.03, 0.05, boomLength, 8), dark);
  boom.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), tailHub.clone().normalize());
  boom.position.copy(tailHub).multiplyScalar(0.5);
  vehicle.add(boom);
  const tailRotor = new THREE.Mesh(new THREE.CircleGeometry(0.13, 20),
    new THREE.MeshLambertMaterial({ color: 0x7f8c8d, side: THREE.DoubleSide, transparent: true, opacity: 0.7 }));
  tailRotor.rotation.y = Math.PI / 2;  // its normal along body y (the tail thrust's axis)
  tailRotor.position.copy(tailHub).add(new THREE.Vector3(0.06, 0, 0));
  vehicle.add(tailRotor);
  for (const side of [-1, 1]) {
    const skid = new THREE.Mesh(new THREE.BoxGeometry(0.03, 0.03, 0.9), dark);
    skid.position.set(side * 0.22, -0.3, 0);
    vehicle.add(skid);
  }
}
const mainHub = D.vehicle.main_rotor_hub_m;
const rotor = new THREE.Group();
rotor.position.copy(bodyFromNed(mainHub[0], mainHub[1], mainHub[2]));
vehicle.add(rotor);
{
  const disk = new THREE.Mesh(new THREE.CircleGeometry(0.8, 40),
    new THREE.MeshLambertMaterial({ color: 0x34495e, side: THREE.DoubleSide, transparent: true, opacity: 0.35 }));
  disk.rotation.x = -Math.PI / 2;  // lying flat: its normal +Y
  rotor.add(disk);
  const rim = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.CircleGeometry(0.8, 40)),
    new THREE.LineBasicMaterial({ color: 0x2c3e50 }));
  rim.rotation.x = -Math.PI / 2;
  rotor.add(rim);
  const thrust = new THREE.ArrowHelper(new THREE.Vector3(0, 1, 0), new THREE.Vector3(0, 0, 0), 0.6, 0x8e44ad, 0.12, 0.06);
  rotor.add(thrust);
}
const gustArrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1, 0x0096c7, 0.3, 0.16);
gustArrow.visible = false;
scene.add(gustArrow);

// Body-to-NED rotation of the Euler angles (yaw psi, pitch theta, roll phi; R = Rz Ry Rx), seen in the scene frame:
// C R C^T with C the NED-to-scene permutation (rows: east, up = -down, south = -north).
const SCENE_AXIS = [1, 2, 0];
const SCENE_SIGN = [1, -1, -1];
const rotation = new THREE.Matrix4();
function attitudeQuaternion(phi, theta, psi, out) {
  const cf = Math.cos(phi), sf = Math.sin(phi), ct = Math.cos(theta), st = Math.sin(theta);
  const cp = Math.cos(psi), sp = Math.sin(psi);
  const Rn = [[ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
    [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
    [-st, sf * ct, cf * ct]];
  const m = (i, j) => SCENE_SIGN[i] * SCENE_SIGN[j] * Rn[SCENE_AXIS[i]][SCENE_AXIS[j]];
  rotation.set(m(0, 0), m(0, 1), m(0, 2), 0, m(1, 0), m(1, 1), m(1, 2), 0, m(2, 0), m(2, 1), m(2, 2), 0, 0, 0, 0, 1);
  return out.setFromRotationMatrix(rotation);
}

// ---- camera: spherical around a target (the vehicle when following, the paths' centre in orbit) ----
const view = { azimuth: 0.8, elevation: 0.35, distance: 7, mode: "follow" };
const orbitDistance = Math.max(6, size.length() * 0.9);
const target = new THREE.Vector3();
function placeCamera() {
  if (view.mode === "follow") target.copy(vehicle.position); else target.copy(center);
  const d = view.distance;
  camera.position.set(target.x + d * Math.cos(view.elevation) * Math.sin(view.azimuth),
    target.y + d * Math.sin(view.elevation), target.z + d * Math.cos(view.elevation) * Math.cos(view.azimuth));
  camera.lookAt(target);
}
{
  let drag = null;
  const el = renderer.domElement;
  el.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; el.setPointerCapture(e.pointerId); });
  el.addEventListener("pointerup", () => { drag = null; });
  el.addEventListener("pointermove", (e) => {
    if (!drag) return;
    view.azimuth -= (e.clientX - drag[0]) * 0.008;
    view.elevation = Math.min(1.5, Math.max(-1.2, view.elevation + (e.clientY - drag[1]) * 0.008));
    drag = [e.clientX, e.clientY];
    requestRender();
  });
  el.addEventListener("wheel", (e) => {
    e.preventDefault();
    view.distance = Math.min(2000, Math.max(1, view.distance * Math.exp(e.deltaY * 0.001)));
    requestRender();
  }, { passive: false });
}
document.getElementById("camera").addEventListener("change", (e) => {
  view.mode = e.target.value;
  view.distance = view.mode === "follow" ? 7 : orbitDistance;
  requestRender();
});

// ---- the state at time t ----
let currentTime = tFirst;
const timeLabel = document.getElementById("time-label");
const slider = document.getElementById("time");
slider.min = String(tFirst);
slider.max = String(tLast);
slider.step = "any";
const quaternion = new THREE.Quaternion();
const up = new THREE.Vector3(0, 1, 0);
const diskNormal = new THREE.Vector3();
const plots = [];

function setTime(t, fromSlider) {
  currentTime = Math.min(tLast, Math.max(tFirst, t));
  const [i, f] = frameAt(currentTime);
  vehicle.position.copy(sceneOf(lerp(R.x, i, f), lerp(R.y, i, f), lerp(R.z, i, f)));
  vehicle.quaternion.copy(attitudeQuaternion(lerpAngle(R.phi, i, f), lerpAngle(R.theta, i, f),
    lerpAngle(R.psi, i, f), quaternion));
  // Main-rotor thrust direction in the body frame, eq (7): (-sin a cos b, cos a sin b, -cos a cos b).
  const a = lerp(R.a, i, f), b = lerp(R.b, i, f);
  diskNormal.copy(bodyFromNed(-Math.sin(a) * Math.cos(b), Math.cos(a) * Math.sin(b), -Math.cos(a) * Math.cos(b)));
  rotor.quaternion.setFromUnitVectors(up, diskNormal.normalize());
  flownSoFar.geometry.setDrawRange(0, i + 1 + (f > 0 ? 1 : 0));
  let windText = "";
  if (hasWind) {
    const w = sceneOf(lerp(R.wind_x, i, f), lerp(R.wind_y, i, f), lerp(R.wind_z, i, f));
    const speed = w.length();
    gustArrow.visible = speed > 1e-3;
    if (gustArrow.visible) {
      const length = Math.min(3, 0.4 + speed);
      gustArrow.setDirection(w.clone().normalize());
      gustArrow.setLength(length, 0.3, 0.16);
      gustArrow.position.copy(vehicle.position).addScaledVector(w.clone().normalize(), -length - 0.9);
      windText = `, wind ${speed.toFixed(2)} m/s`;
    }
  }
  timeLabel.textContent = `t = ${currentTime.toFixed(3)} s${windText}`;
  if (!fromSlider) slider.value = String(currentTime);
  for (const p of plots) p.moveCursor(currentTime);
  renderNow();
}

let renderPending = false;
function renderNow() {
  placeCamera();
  renderer.render(scene, camera);
}
function requestRender() {
  if (renderPending) return;
  renderPending = true;
  requestAnimationFrame(() => { renderPending = false; renderNow(); });
}

// ---- play, pause, speed ----
let playing = false;
let lastFrameMs = 0;
const playButton = document.getElementById("play");
const speedSelect = document.getElementById("speed");
function tick(ms) {
  if (!playing) return;
  const dt = Math.min(0.1, (ms - lastFrameMs) / 1000) * Number(speedSelect.value);
  lastFrameMs = ms;
  if (currentTime >= tLast) { setPlaying(false); return; }
  setTime(currentTime + dt, false);
  requestAnimationFrame(tick);
}
function setPlaying(on) {
  playing = on;
  playButton.textContent = on ? "Pause" : "Play";
  if (on) {
    if (currentTime >= tLast) setTime(tFirst, false);
    lastFrameMs = performance.now();
    requestAnimationFrame(tick);
  }
}
playButton.addEventListener("click", () => setPlaying(!playing));
slider.addEventListener("input", () => setTime(Number(slider.value), true));

// ---- legend of the 3D view ----
{
  const items = [["flown", COLORS.truth], ["reference", COLORS.reference]];
  if (hasEstimate) items.push(["estimate", COLORS.estimate]);
  items.push(["thrust direction", "#8e44ad"]);
  if (hasWind) items.push(["wind (gust) arrow", "#0096c7"]);
  items.push(["north, east, up at the origin", "linear-gradient(90deg, #c0392b 33%, #27ae60 33% 66%, #2c3e50 66%)"]);
  document.getElementById("legend-3d").innerHTML =
    items.map(([label, color]) => `<span><i style="background:${color}"></i>${label}</span>`).join("");
}

// ---- time plots ----
const plotsDiv = document.getElementById("plots");
function plotWidth() { return Math.max(360, Math.floor(plotsDiv.clientWidth / Math.max(1, Math.floor(plotsDiv.clientWidth / 430))) - 24); }
for (const p of D.plots) {
  const div = document.createElement("div");
  div.className = "plot";
  div.id = `plot-${p.id}`;
  plotsDiv.appendChild(div);
  const data = [p.x, ...p.series.map((s) => s.values)];
  let lo = Infinity, hi = -Infinity;
  for (const s of p.series) for (const v of s.values) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  if (p.limits) {  // a limit near the data is shown in the plot's range
    const span = Math.max(hi - lo, 1e-9);
    if (p.limits[0] >= lo - 0.5 * span) lo = Math.min(lo, p.limits[0]);
    if (p.limits[1] <= hi + 0.5 * span) hi = Math.max(hi, p.limits[1]);
  }
  const pad = Math.max((hi - lo) * 0.06, 1e-6);
  const drawShading = (u) => {
    if (!p.on_limit) return;
    const g = u.ctx;
    g.save();
    g.fillStyle = "rgba(208, 2, 27, 0.16)";
    for (const [a, b] of p.on_limit) {
      const x0 = u.valToPos(a, "x", true), x1 = u.valToPos(b, "x", true);
      g.fillRect(x0, u.bbox.top, Math.max(1, x1 - x0), u.bbox.height);
    }
    g.restore();
  };
  const drawLimits = (u) => {
    if (!p.limits) return;
    const g = u.ctx;
    g.save();
    g.strokeStyle = "#d0021b"; g.setLineDash([6, 4]); g.lineWidth = 1;
    for (const v of p.limits) {
      const y = u.valToPos(v, "y", true);
      if (y < u.bbox.top || y > u.bbox.top + u.bbox.height) continue;
      g.beginPath(); g.moveTo(u.bbox.left, y); g.lineTo(u.bbox.left + u.bbox.width, y); g.stroke();
    }
    g.restore();
  };
  // The estimate's 1-sigma band: filled between its two edges (uPlot's series indices count the time as 0).
  const lowerEdge = p.series.findIndex((s) => s.label === "estimate - 1 sigma") + 1;
  const upperEdge = p.series.findIndex((s) => s.label === "estimate + 1 sigma") + 1;
  const bands = lowerEdge > 0 && upperEdge > 0 ? [{ series: [upperEdge, lowerEdge], fill: "rgba(217, 119, 6, 0.15)" }] : [];
  const u = new uPlot({
    bands,
    title: p.title,
    width: plotWidth(),
    height: 210,
    scales: { x: { time: false }, y: { range: [lo - pad, hi + pad] } },
    cursor: { sync: { key: "helitrack" } },
    series: [{ label: "t [s]" }, ...p.series.map((s) => ({
      label: s.label, stroke: COLORS[s.kind] || "#444", width: s.kind === "sigma" ? 1 : 1.5,
      dash: s.kind === "reference" ? [6, 4] : undefined, points: { show: false },
    }))],
    axes: [{ label: "t [s]" }, { label: p.unit, size: 60 }],
    hooks: { drawClear: [drawShading], draw: [drawLimits] },
  }, data, div);
  const line = document.createElement("div");
  line.className = "cursor-t";
  u.over.appendChild(line);
  let down = null;
  u.over.addEventListener("mousedown", (e) => { down = [e.clientX, e.clientY]; });
  u.over.addEventListener("mouseup", (e) => {
    if (down && Math.abs(e.clientX - down[0]) < 3 && Math.abs(e.clientY - down[1]) < 3 && u.cursor.left >= 0)
      setTime(u.posToVal(u.cursor.left, "x"), false);
    down = null;
  });
  const entry = {
    id: p.id, uplot: u,
    moveCursor(t) {
      const x = u.valToPos(t, "x");
      line.style.display = x >= 0 && x <= u.over.clientWidth ? "block" : "none";
      line.style.left = `${x}px`;
    },
  };
  u.hooks.setScale = [() => entry.moveCursor(currentTime)];
  plots.push(entry);
}

// ---- metrics and scenario ----
{
  const rows = [];
  const walk = (prefix, v) => {
    if (v !== null && typeof v === "object" && !Array.isArray(v)) {
      for (const k of Object.keys(v)) walk(prefix ? `${prefix}.${k}` : k, v[k]);
      return;
    }
    const text = typeof v === "number" ? (Number.isInteger(v) ? String(v) : v.toPrecision(6)) :
      Array.isArray(v) ? v.map((x) => (typeof x === "number" ? x.toPrecision(6) : String(x))).join(", ") : String(v);
    rows.push(`<tr><td>${prefix}</td><td class="num">${text}</td></tr>`);
  };
  walk("", D.metrics);
  document.getElementById("metrics").innerHTML = `<tr><th>metric</th><th>value</th></tr>${rows.join("")}`;
  document.getElementById("scenario").textContent = D.scenario_text;
}

window.addEventListener("resize", () => {
  renderer.setSize(sceneDiv.clientWidth, sceneDiv.clientHeight);
  camera.aspect = sceneDiv.clientWidth / sceneDiv.clientHeight;
  camera.updateProjectionMatrix();
  for (const p of plots) p.uplot.setSize({ width: plotWidth(), height: 210 });
  setTime(currentTime, false);
});

setTime(tFirst, false);
// For tests and scripts: the replay's state (docs/report.md, "The page's window.helitrackReport").
window.helitrackReport = {
  ready: true,
  openedMs: performance.now(),
  frames: n,
  time: () => currentTime,
  setTime: (t) => setTime(t, false),
  vehicle,
  rotor,
  gustArrow,
  renderer,
  plots,
  sceneOfNed: (x, y, z) => sceneOf(x, y, z).toArray(),
};
