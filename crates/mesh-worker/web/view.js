// The live view's page logic (served by `mesh-worker --serve`, crates/mesh-worker/src/serve.rs).
// Reads the binary messages of /ws (layout: docs/view.md), draws the deformed surface with
// three.js, the probes, the anchors coloured by their force, the contact regions, and a strip
// chart of the contact force and each anchor's force against the device clock. Says plainly
// when the data is stale or the worker is gone, and reconnects by itself.
//
// For tests: #frames carries data-frames (frame messages received) and data-drawn (frames
// drawn); <body data-state> is waiting | live | stale | disconnected.
import * as THREE from './three.bundle.js';

const MAGIC = 0x564b5342; // "BSKV" little-endian
const VERSION = 1;
const KIND_REST = 1, KIND_FRAME = 2, KIND_STATUS = 3;
const REST_HEADER = 40, FRAME_HEADER = 72, CONTACT_FLOATS = 8;
const STATE_WAITING = 0, STATE_LIVE = 1, STATE_STALE = 2;
const CHART_SECONDS = 10;
const MAX_TOOLS = 8, MAX_CONTACTS = 16;

const $ = (id) => document.getElementById(id);
const framesEl = $('frames');
const body = document.body;

// ---- three.js scene ------------------------------------------------------------------
const host = $('scene');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
host.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2126);
const camera = new THREE.PerspectiveCamera(40, 1, 1e-4, 100);
camera.position.set(0.15, -0.25, 0.15);
camera.up.set(0, 0, 1);
const controls = new THREE.OrbitControls(camera, renderer.domElement);
controls.enableDamping = true;
scene.add(new THREE.HemisphereLight(0xffffff, 0x334455, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(1, -1, 2);
scene.add(sun);
const grid = new THREE.GridHelper(1, 20, 0x445566, 0x2a3138);
grid.rotation.x = Math.PI / 2;
scene.add(grid);

const surfaceMaterial = new THREE.MeshStandardMaterial({
  vertexColors: true, side: THREE.DoubleSide, roughness: 0.65, metalness: 0.0,
});
let mesh = null;        // THREE.Mesh of the object
let rest = null;        // { hash, name, V, T, A, positions, anchorVertex, anchorKind, probeRadius, size }
let anchorMesh = null;  // InstancedMesh, one sphere per anchor
const probeMeshes = [];
const contactMeshes = [];
const probeMaterial = new THREE.MeshStandardMaterial({ color: 0xd0d4d8, transparent: true, opacity: 0.55, roughness: 0.3 });
const contactMaterial = new THREE.MeshBasicMaterial({ color: 0xff9a1f, transparent: true, opacity: 0.6, side: THREE.DoubleSide, depthTest: false });
for (let i = 0; i < MAX_TOOLS; i++) {
  const m = new THREE.Mesh(new THREE.SphereGeometry(1, 24, 16), probeMaterial);
  m.visible = false;
  scene.add(m);
  probeMeshes.push(m);
}
for (let i = 0; i < MAX_CONTACTS; i++) {
  const m = new THREE.Mesh(new THREE.RingGeometry(0.85, 1, 40), contactMaterial);
  m.visible = false;
  m.renderOrder = 2;
  scene.add(m);
  contactMeshes.push(m);
}

function resize() {
  const w = host.clientWidth || 1, h = host.clientHeight || 1;
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  const c = $('chart');
  c.width = c.clientWidth * (window.devicePixelRatio || 1);
  c.height = c.clientHeight * (window.devicePixelRatio || 1);
}
window.addEventListener('resize', resize);
resize();

// colour map: 0 -> blue, 0.5 -> green-yellow, 1 -> red
const tmpColor = new THREE.Color();
function heat(t, out) {
  const x = Math.min(Math.max(t, 0), 1);
  return out.setHSL((1 - x) * 0.66, 0.85, 0.5);
}

// ---- messages ------------------------------------------------------------------------
function preamble(dv) {
  if (dv.byteLength < 8 || dv.getUint32(0, true) !== MAGIC || dv.getUint16(4, true) !== VERSION) {
    return -1;
  }
  return dv.getUint16(6, true);
}

function onRest(buf, dv) {
  const hash = dv.getBigUint64(8, true);
  const V = dv.getUint32(16, true), T = dv.getUint32(20, true), A = dv.getUint32(24, true);
  const L = dv.getUint32(28, true);
  const probeRadius = dv.getFloat32(32, true);
  const name = new TextDecoder().decode(new Uint8Array(buf, REST_HEADER, L));
  let at = REST_HEADER + Math.ceil(L / 4) * 4;
  const positions = new Float32Array(buf.slice(at, at + 12 * V)); at += 12 * V;
  const index = new Uint32Array(buf.slice(at, at + 12 * T)); at += 12 * T;
  const anchorVertex = new Uint32Array(buf.slice(at, at + 4 * A)); at += 4 * A;
  const anchorKind = new Uint8Array(buf.slice(at, at + A));

  if (mesh) { scene.remove(mesh); mesh.geometry.dispose(); }
  if (anchorMesh) { scene.remove(anchorMesh); anchorMesh.geometry.dispose(); anchorMesh.material.dispose(); }
  const geometry = new THREE.BufferGeometry();
  const pos = new THREE.BufferAttribute(positions.slice(), 3);
  pos.setUsage(THREE.DynamicDrawUsage);
  geometry.setAttribute('position', pos);
  const col = new THREE.BufferAttribute(new Float32Array(3 * V).fill(0.35), 3);
  col.setUsage(THREE.DynamicDrawUsage);
  geometry.setAttribute('color', col);
  geometry.setIndex(new THREE.BufferAttribute(index, 1));
  geometry.computeVertexNormals();
  geometry.computeBoundingSphere();
  mesh = new THREE.Mesh(geometry, surfaceMaterial);
  scene.add(mesh);
  const sphere = geometry.boundingSphere;
  const size = Math.max(sphere.radius, 1e-3);
  const newScene = !rest || rest.hash !== hash;
  rest = { hash, name, V, T, A, positions, anchorVertex, anchorKind, probeRadius, size, maxDisp: 1e-4, maxForce: 1e-3 };

  anchorMesh = new THREE.InstancedMesh(new THREE.SphereGeometry(size * 0.035, 16, 12),
    new THREE.MeshStandardMaterial({ roughness: 0.4 }), Math.max(A, 1));
  anchorMesh.count = A;
  anchorMesh.renderOrder = 3;
  const m = new THREE.Matrix4();
  for (let j = 0; j < A; j++) {
    const v = anchorVertex[j];
    m.makeTranslation(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
    anchorMesh.setMatrixAt(j, m);
    anchorMesh.setColorAt(j, heat(0, tmpColor));
  }
  scene.add(anchorMesh);
  for (const p of probeMeshes) p.scale.setScalar(probeRadius > 0 ? probeRadius : size * 0.06);
  if (newScene) {
    grid.scale.setScalar(size * 4);
    grid.position.set(sphere.center.x, sphere.center.y, sphere.center.z - sphere.radius);
    controls.target.copy(sphere.center);
    camera.position.set(sphere.center.x + 2.2 * size, sphere.center.y - 3.2 * size, sphere.center.z + 2.0 * size);
    camera.near = size * 0.01;
    camera.far = size * 100;
    camera.updateProjectionMatrix();
    chart.reset(A);
  }
  $('name').textContent = name;
  $('size').textContent = `(${V} vertices, ${T} triangles, ${A} anchors)`;
}

let pending = null;     // newest undrawn frame
let frames = 0;
let rateWindow = [];
function onFrame(buf, dv) {
  if (!rest || dv.getBigUint64(8, true) !== rest.hash) return; // a frame of a scene not (yet) known
  const f = {
    sequence: dv.getBigUint64(16, true),
    deviceTimeNs: dv.getBigUint64(32, true),
    V: dv.getUint32(48, true), A: dv.getUint32(52, true),
    K: dv.getUint32(56, true), C: dv.getUint32(60, true),
    contactForce: dv.getFloat32(64, true),
  };
  if (f.V !== rest.V) return;
  let at = FRAME_HEADER;
  f.positions = new Float32Array(buf, at, 3 * f.V); at += 12 * f.V;
  f.anchorForce = new Float32Array(buf, at, f.A); at += 4 * f.A;
  f.tools = new Float32Array(buf, at, 3 * f.K); at += 12 * f.K;
  f.contacts = new Float32Array(buf, at, CONTACT_FLOATS * f.C);
  pending = f;
  frames += 1;
  framesEl.dataset.frames = String(frames);
  framesEl.textContent = String(frames);
  const now = performance.now();
  rateWindow.push(now);
  while (rateWindow.length && rateWindow[0] < now - 1000) rateWindow.shift();
  chart.push(Number(f.deviceTimeNs) * 1e-9, f.contactForce, f.anchorForce);
  lastData = now;
  setState('live', `live: ${name()} at ${rateWindow.length} frames/s`);
}

function name() { return rest ? rest.name : ''; }

function onStatus(dv) {
  const state = dv.getUint32(8, true), age = dv.getFloat64(16, true);
  lastData = performance.now();
  if (state === STATE_WAITING) {
    setState('waiting', 'waiting: mesh-worker is up, no frame yet (is haptic-server running?)');
  } else if (state === STATE_STALE) {
    setState('stale', `STALE: no new frame for ${age.toFixed(1)} s - haptic-server stopped or the worker lost it; showing the last shape`);
  } else if (state === STATE_LIVE && body.dataset.state !== 'live') {
    setState('live', 'live');
  }
}

function setState(state, text) {
  body.dataset.state = state;
  $('banner').textContent = text;
}

// ---- drawing ---------------------------------------------------------------------------
const tmpM = new THREE.Matrix4();
const zAxis = new THREE.Vector3(0, 0, 1);
const tmpN = new THREE.Vector3();
function draw(f) {
  const pos = mesh.geometry.attributes.position;
  const col = mesh.geometry.attributes.color;
  const p = pos.array, c = col.array, r = rest.positions;
  let maxDisp = 0;
  for (let i = 0; i < p.length; i += 3) {
    p[i] = f.positions[i]; p[i + 1] = f.positions[i + 1]; p[i + 2] = f.positions[i + 2];
    const dx = p[i] - r[i], dy = p[i + 1] - r[i + 1], dz = p[i + 2] - r[i + 2];
    const d = Math.sqrt(dx * dx + dy * dy + dz * dz);
    c[i] = d; // magnitude first, coloured below once the maximum is known
    if (d > maxDisp) maxDisp = d;
  }
  rest.maxDisp = Math.max(rest.maxDisp * 0.995, maxDisp, 1e-4);
  for (let i = 0; i < c.length; i += 3) {
    heat(c[i] / rest.maxDisp, tmpColor);
    c[i] = tmpColor.r; c[i + 1] = tmpColor.g; c[i + 2] = tmpColor.b;
  }
  pos.needsUpdate = true;
  col.needsUpdate = true;
  mesh.geometry.computeVertexNormals();

  let maxForce = 0;
  for (let j = 0; j < f.A; j++) maxForce = Math.max(maxForce, f.anchorForce[j]);
  rest.maxForce = Math.max(rest.maxForce * 0.999, maxForce, 1e-3);
  for (let j = 0; j < Math.min(f.A, rest.A); j++) {
    const v = rest.anchorVertex[j];
    tmpM.makeTranslation(p[3 * v], p[3 * v + 1], p[3 * v + 2]);
    anchorMesh.setMatrixAt(j, tmpM);
    anchorMesh.setColorAt(j, heat(f.anchorForce[j] / rest.maxForce, tmpColor));
  }
  anchorMesh.instanceMatrix.needsUpdate = true;
  if (anchorMesh.instanceColor) anchorMesh.instanceColor.needsUpdate = true;

  for (let k = 0; k < MAX_TOOLS; k++) {
    const m = probeMeshes[k];
    m.visible = k < f.K;
    if (m.visible) m.position.set(f.tools[3 * k], f.tools[3 * k + 1], f.tools[3 * k + 2]);
  }
  for (let k = 0; k < MAX_CONTACTS; k++) {
    const m = contactMeshes[k];
    m.visible = k < f.C;
    if (!m.visible) continue;
    const o = CONTACT_FLOATS * k, a = f.contacts;
    m.position.set(a[o], a[o + 1], a[o + 2]);
    tmpN.set(a[o + 3], a[o + 4], a[o + 5]);
    if (tmpN.lengthSq() > 0) m.quaternion.setFromUnitVectors(zAxis, tmpN.normalize());
    m.scale.setScalar(Math.max(a[o + 6], rest.size * 0.01));
  }
  $('seq').textContent = String(f.sequence);
  $('force').textContent = f.contactForce.toFixed(3);
  $('anchor-max').textContent = maxForce.toFixed(3);
  $('probes').textContent = String(f.K);
  $('contacts').textContent = String(f.C);
  $('rate').textContent = String(rateWindow.length);
  framesEl.dataset.drawn = String(Number(framesEl.dataset.drawn) + 1);
}

// ---- strip chart -----------------------------------------------------------------------
const chart = {
  t: [], contact: [], anchors: [], count: 0, dirty: true,
  reset(a) { this.t = []; this.contact = []; this.anchors = []; this.count = a; this.dirty = true; },
  push(t, contact, anchorForce) {
    if (this.t.length && t < this.t[this.t.length - 1]) this.reset(this.count); // a new server: new clock
    this.t.push(t); this.contact.push(contact); this.anchors.push(Float32Array.from(anchorForce));
    this.dirty = true;
    while (this.t.length && this.t[0] < t - CHART_SECONDS) {
      this.t.shift(); this.contact.shift(); this.anchors.shift();
    }
  },
  draw() {
    const c = $('chart'), g = c.getContext('2d');
    const W = c.width, H = c.height, s = (window.devicePixelRatio || 1);
    g.clearRect(0, 0, W, H);
    const left = 48 * s, right = 150 * s, top = 10 * s, bottom = 22 * s;
    const w = W - left - right, h = H - top - bottom;
    const n = this.t.length;
    let max = 0.1, anchorMax = 0;
    for (let i = 0; i < n; i++) {
      max = Math.max(max, this.contact[i]);
      for (const x of this.anchors[i]) anchorMax = Math.max(anchorMax, x);
    }
    max = Math.max(max, anchorMax);
    max *= 1.1;
    const t1 = n ? this.t[n - 1] : 0, t0 = t1 - CHART_SECONDS;
    const X = (t) => left + ((t - t0) / CHART_SECONDS) * w;
    const Y = (v) => top + h - (v / max) * h;
    g.font = `${11 * s}px system-ui, sans-serif`;
    g.strokeStyle = '#333'; g.fillStyle = '#9aa'; g.lineWidth = 1;
    for (let k = 0; k <= 4; k++) {
      const v = (max * k) / 4, y = Y(v);
      g.beginPath(); g.moveTo(left, y); g.lineTo(left + w, y); g.stroke();
      g.fillText(v.toFixed(v < 1 ? 2 : 1), 4 * s, y + 4 * s);
    }
    g.fillText(`device time, last ${CHART_SECONDS} s`, left, H - 6 * s);
    const line = (values, color, width) => {
      g.strokeStyle = color; g.lineWidth = width * s; g.beginPath();
      for (let i = 0; i < n; i++) {
        const x = X(this.t[i]), y = Y(values(i));
        if (i) g.lineTo(x, y); else g.moveTo(x, y);
      }
      g.stroke();
    };
    const A = n ? this.anchors[n - 1].length : 0;
    for (let j = 0; j < A; j++) {
      line((i) => this.anchors[i][j] ?? 0, `hsl(${(j * 360) / Math.max(A, 1)},70%,60%)`, 1);
    }
    line((i) => this.contact[i], '#ffffff', 2.5);
    g.fillStyle = '#fff';
    g.fillText('contact force [N]', left + w + 10 * s, top + 10 * s);
    g.fillStyle = '#9aa';
    g.fillText(`${A} anchor forces (thin)`, left + w + 10 * s, top + 26 * s);
    // the skeleton tier's load paths end at the supports: its anchors carry no force
    if (n && anchorMax === 0) g.fillText('(all 0 in this model tier)', left + w + 10 * s, top + 58 * s);
    if (n) g.fillText(`now ${this.contact[n - 1].toFixed(3)} N`, left + w + 10 * s, top + 42 * s);
  },
};

// ---- connection ------------------------------------------------------------------------
let socket = null;
let lastData = 0;
let retryMs = 500;
function connect() {
  const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`;
  socket = new WebSocket(url);
  socket.binaryType = 'arraybuffer';
  socket.onopen = () => { retryMs = 500; lastData = performance.now(); setState('waiting', 'connected, waiting for data'); };
  socket.onmessage = (ev) => {
    if (!(ev.data instanceof ArrayBuffer)) return;
    const dv = new DataView(ev.data);
    switch (preamble(dv)) {
      case KIND_REST: onRest(ev.data, dv); break;
      case KIND_FRAME: onFrame(ev.data, dv); break;
      case KIND_STATUS: onStatus(dv); break;
      default: break;
    }
  };
  socket.onclose = () => {
    socket = null;
    setState('disconnected', `DISCONNECTED: mesh-worker is gone; showing the last shape, reconnecting in ${(retryMs / 1000).toFixed(1)} s`);
    setTimeout(connect, retryMs);
    retryMs = Math.min(retryMs * 2, 5000);
  };
  socket.onerror = () => { /* onclose follows */ };
}
connect();

// the stream sends a status every 250 ms: silence means the connection is dead even if no
// close event came (a frozen worker, a suspended laptop)
setInterval(() => {
  if (socket && socket.readyState === WebSocket.OPEN && performance.now() - lastData > 2000) {
    setState('stale', 'STALE: no data from mesh-worker for 2 s; reconnecting');
    socket.close();
  }
}, 500);

// draw only when something changed (a new frame, the camera, the window): software WebGL
// on a small machine has no time to spare
let lastChart = 0;
let dirty = true;
controls.addEventListener('change', () => { dirty = true; });
window.addEventListener('resize', () => { dirty = true; chart.dirty = true; });
function animate(now) {
  requestAnimationFrame(animate);
  if (pending && mesh) { draw(pending); pending = null; dirty = true; }
  if (controls.update()) dirty = true;
  if (dirty) { renderer.render(scene, camera); dirty = false; }
  if (chart.dirty && now - lastChart > 50) { chart.draw(); chart.dirty = false; lastChart = now; }
}
requestAnimationFrame(animate);
