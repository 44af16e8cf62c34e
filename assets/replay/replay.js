// The replay page of netcast (replay.html): the data embedded in #netcast-data,
// drawn with three.js (embedded through the import map). docs/outputs.md
// describes the data; crates/netcast-io/src/replay.rs writes them.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { Lut } from 'three/addons/math/Lut.js';
import { LineSegments2 } from 'three/addons/lines/LineSegments2.js';
import { LineSegmentsGeometry } from 'three/addons/lines/LineSegmentsGeometry.js';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';

const DATA = JSON.parse(document.getElementById('netcast-data').textContent);
// Line colours of the cases, as in the figures (Tableau 10).
const PALETTE = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#e377c2', '#17becf'];
const SVG = 'http://www.w3.org/2000/svg';
const PILOT_RADIUS_M = 0.25;
const LINE_WIDTH_PX = 2;

function bytes(b64) {
  const s = atob(b64);
  const a = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
  return a;
}

// Positions in metres, frame after frame, node after node, x y z.
function decodePositions(c) {
  const raw = bytes(c.positions);
  const view = new DataView(raw.buffer);
  const out = new Float32Array(raw.length / 2);
  for (let k = 0; k < out.length; k++) {
    const d = k % 3;
    out[k] = c.origin_m[d] + view.getUint16(2 * k, true) * c.scale_m[d];
  }
  return out;
}

// The tension colour of each code: code 0 (slack) and 1..codes on the map.
const scale = DATA.tension;
const lut = new Lut('rainbow', 512);
const codeColour = [];
for (let k = 0; k <= scale.codes; k++) {
  // The map's colours are sRGB (as the colour bar shows them): the renderer works in linear.
  codeColour.push(lut.getColor(k / scale.codes).clone().convertSRGBToLinear());
}

// The value (0..1 on the colour bar) of tension t, N, as the codes place it.
function barPosition(t) {
  const x = Math.log(t / scale.lo_n) / Math.log(scale.hi_n / scale.lo_n);
  return (1 + x * (scale.codes - 1)) / scale.codes;
}

const view = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setClearColor(0xffffff, 1);
renderer.setScissorTest(true);
view.appendChild(renderer.domElement);

const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 2000);
camera.up.set(0, 0, 1); // the launch axis z is up
const controls = new OrbitControls(camera, renderer.domElement);

// A target body (a scenario with one): its mesh, posed at each frame.
function makeTarget(t) {
  let g;
  if (t.shape === 'sphere') g = new THREE.SphereGeometry(t.radius, 32, 16);
  else if (t.shape === 'box') g = new THREE.BoxGeometry(2 * t.half_extents[0], 2 * t.half_extents[1], 2 * t.half_extents[2]);
  else if (t.shape === 'cylinder') g = new THREE.CylinderGeometry(t.radius, t.radius, t.length, 32).rotateX(Math.PI / 2);
  else throw new Error(`unknown target shape ${t.shape}`);
  const m = new THREE.Mesh(g, new THREE.MeshLambertMaterial({ color: 0x9a8f7a, transparent: true, opacity: 0.75 }));
  m.name = 'target';
  return m;
}

function poseTarget(mesh, t, f) {
  const p = t.poses[Math.min(f, t.poses.length - 1)];
  mesh.position.set(p[0], p[1], p[2]);
  mesh.quaternion.set(p[3], p[4], p[5], p[6]);
}

// One case: its scene, its decoded frames, and how to show frame f.
function makeCase(c, k) {
  const pos = decodePositions(c);
  const ten = bytes(c.tensions);
  const links = c.class.length;
  const scene = new THREE.Scene();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.0));
  const sun = new THREE.DirectionalLight(0xffffff, 1.5);
  sun.position.set(10, -20, 30);
  scene.add(sun);
  const material = new LineMaterial({ linewidth: LINE_WIDTH_PX, vertexColors: true });
  const geometry = new LineSegmentsGeometry();
  const net = new LineSegments2(geometry, material);
  net.frustumCulled = false;
  scene.add(net);
  const pilotGeometry = new THREE.SphereGeometry(PILOT_RADIUS_M, 24, 12);
  const pilotMaterial = new THREE.MeshLambertMaterial({ color: 0x555555 });
  const pilots = c.pilots.map(() => new THREE.Mesh(pilotGeometry, pilotMaterial));
  scene.add(...pilots);
  const launcher = new THREE.Mesh(new THREE.BoxGeometry(0.4, 0.4, 0.4), new THREE.MeshLambertMaterial({ color: 0x111111 }));
  scene.add(launcher);
  scene.add(new THREE.AxesHelper(2));
  const target = c.target ? makeTarget(c.target) : null;
  if (target) scene.add(target);
  // One buffer of every segment, filled with the visible ones first at each frame
  // (the drawn instance count is fixed at the first render: never reallocate).
  const xyz = new Float32Array(6 * links);
  const rgb = new Float32Array(6 * links);
  geometry.setPositions(xyz);
  geometry.setColors(rgb);
  const frames = c.frames.row.length;
  const times = c.frames.row.map((r) => c.series.t_s[r]);
  function show(f) {
    const base = 3 * c.nodes * f;
    const out = c.frames.released[f] + 1;
    let n = 0;
    for (let l = 0; l < links; l++) {
      const a = c.links[2 * l], b = c.links[2 * l + 1];
      if (c.rank[a] > out || c.rank[b] > out) continue;
      const col = codeColour[ten[f * links + l]];
      for (const [j, node] of [[0, a], [3, b]]) {
        xyz[6 * n + j] = pos[base + 3 * node];
        xyz[6 * n + j + 1] = pos[base + 3 * node + 1];
        xyz[6 * n + j + 2] = pos[base + 3 * node + 2];
        rgb[6 * n + j] = col.r; rgb[6 * n + j + 1] = col.g; rgb[6 * n + j + 2] = col.b;
      }
      n++;
    }
    geometry.attributes.instanceStart.data.needsUpdate = true;
    geometry.attributes.instanceColorStart.data.needsUpdate = true;
    geometry.instanceCount = n;
    c.pilots.forEach((node, i) => pilots[i].position.set(pos[base + 3 * node], pos[base + 3 * node + 1], pos[base + 3 * node + 2]));
    if (target) poseTarget(target, c.target, f);
  }
  // Centre of the net and pilots at each frame, and their largest distance from it.
  const centre = new Float32Array(3 * frames);
  let reach = 0;
  const v = new THREE.Vector3(), m = new THREE.Vector3();
  for (let f = 0; f < frames; f++) {
    m.set(0, 0, 0);
    let count = 0;
    for (let i = 0; i < c.nodes; i++) {
      if (c.rank[i] === 0) { m.add(v.fromArray(pos, 3 * (c.nodes * f + i))); count++; }
    }
    m.divideScalar(Math.max(count, 1)).toArray(centre, 3 * f);
    for (let i = 0; i < c.nodes; i++) {
      if (c.rank[i] === 0) reach = Math.max(reach, v.fromArray(pos, 3 * (c.nodes * f + i)).distanceTo(m));
    }
  }
  let now = 0;
  const show0 = show;
  // Where node i of the frame shown is, in world coordinates.
  const at = (i) => new THREE.Vector3().fromArray(pos, 3 * (c.nodes * now + i));
  return { data: c, colour: PALETTE[k % PALETTE.length], scene, material, geometry, at,
    show: (f) => { now = f; show0(f); }, frame: () => now, frames, times, centre, reach, label: null };
}

let cases;
try {
  cases = DATA.cases.map(makeCase);
} catch (e) {
  document.getElementById('error').textContent = `cannot read the replay data: ${e}`;
  throw e;
}
document.title = DATA.title;
document.getElementById('title').textContent = DATA.title;

// The clock: the frames of the case with the most frames; each case shows its
// latest frame at or before that time.
const clock = cases.reduce((a, b) => (b.frames > a.frames ? b : a)).times;
const slider = document.getElementById('slider');
slider.max = String(clock.length - 1);

function frameAt(c, t) {
  let lo = 0, hi = c.frames - 1;
  if (t >= c.times[hi]) return hi;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (c.times[mid] <= t) lo = mid; else hi = mid - 1;
  }
  return lo;
}

// The readouts table: one row per case.
const tbody = document.querySelector('#readouts tbody');
for (const [k, c] of cases.entries()) {
  const tr = document.createElement('tr');
  tr.innerHTML = `<td><span class="swatch" style="background:${c.colour}"></span></td><td class="area"></td><td class="distance"></td>`;
  tr.firstChild.append(c.data.name);
  tr.dataset.case = String(k);
  tbody.append(tr);
  c.areaCell = tr.querySelector('.area');
  c.distanceCell = tr.querySelector('.distance');
  const label = document.createElement('div');
  label.className = 'label';
  label.style.borderColor = c.colour;
  label.textContent = c.data.name;
  view.append(label);
  c.label = label;
}

// The colour bar: the map's own canvas, with log ticks.
{
  const bar = document.getElementById('colourbar');
  bar.append(lut.createCanvas());
  const ticks = document.createElement('div');
  ticks.className = 'ticks';
  const put = (p, text) => {
    const s = document.createElement('span');
    s.style.top = `${(1 - p) * 100}%`;
    s.textContent = text;
    ticks.append(s);
  };
  for (let e = Math.ceil(Math.log10(scale.lo_n)); e <= Math.floor(Math.log10(scale.hi_n)); e++) {
    const t = 10 ** e;
    const p = barPosition(t);
    if (p < 0.93 && p > 0.07) put(p, `${t >= 1 ? t.toFixed(0) : t} N`);
  }
  put(1, `${scale.hi_n.toPrecision(3)} N (largest shown)`);
  put(0, `slack or < ${scale.lo_n.toPrecision(2)} N`);
  bar.append(ticks);
}

// The area chart: every case's spread area against time, the effective-working
// line and a cursor at the current time.
const chart = document.getElementById('chart');
const cursor = document.createElementNS(SVG, 'line');
let chartX;
function drawChart() {
  const W = chart.clientWidth || 280, H = chart.clientHeight || 190;
  const m = { l: 40, r: 8, t: 8, b: 26 };
  chart.setAttribute('viewBox', `0 0 ${W} ${H}`);
  chart.replaceChildren();
  const tMax = Math.max(...cases.map((c) => c.data.series.t_s.at(-1)));
  const aMax = 1.05 * Math.max(...cases.flatMap((c) => [c.data.design_area_m2, ...c.data.series.spread_area_m2]));
  const x = (t) => m.l + (t / tMax) * (W - m.l - m.r);
  const y = (a) => H - m.b - (a / aMax) * (H - m.t - m.b);
  chartX = x;
  const el = (name, attrs, text) => {
    const e = document.createElementNS(SVG, name);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    chart.append(e);
    return e;
  };
  el('rect', { x: m.l, y: m.t, width: W - m.l - m.r, height: H - m.t - m.b, fill: 'none', stroke: '#999' });
  for (const c of cases) {
    const s = c.data.series;
    const pts = s.t_s.map((t, i) => `${x(t).toFixed(1)},${y(s.spread_area_m2[i]).toFixed(1)}`).join(' ');
    el('polyline', { points: pts, fill: 'none', stroke: c.colour, 'stroke-width': 1.5 });
  }
  const eff = cases[0].data.effective_area_m2;
  el('line', { x1: m.l, x2: W - m.r, y1: y(eff), y2: y(eff), stroke: '#000', 'stroke-dasharray': '5 3' });
  el('text', { x: m.l - 4, y: y(0), 'text-anchor': 'end', 'font-size': 11 }, '0');
  el('text', { x: m.l - 4, y: y(eff) + 4, 'text-anchor': 'end', 'font-size': 11 }, eff.toFixed(0));
  el('text', { x: m.l, y: H - 10, 'font-size': 11 }, '0');
  el('text', { x: W - m.r, y: H - 10, 'text-anchor': 'end', 'font-size': 11 }, `${tMax.toFixed(2)} s`);
  el('text', { x: (m.l + W - m.r) / 2, y: H - 10, 'text-anchor': 'middle', 'font-size': 11 }, 'time');
  el('text', { x: 10, y: (m.t + H - m.b) / 2, 'font-size': 11, transform: `rotate(-90 10 ${(m.t + H - m.b) / 2})`, 'text-anchor': 'middle' }, 'm²');
  cursor.setAttribute('y1', m.t);
  cursor.setAttribute('y2', H - m.b);
  cursor.setAttribute('stroke', '#000');
  cursor.setAttribute('stroke-width', 1.5);
  chart.append(cursor);
}

// Shows clock frame i in every case: the scenes, the readouts and the cursor.
const timeEl = document.getElementById('time');
let current = 0;
function setFrame(i) {
  current = Math.max(0, Math.min(clock.length - 1, i));
  const t = clock[current];
  slider.value = String(current);
  timeEl.dataset.value = String(t);
  timeEl.textContent = `t = ${t.toFixed(2)} s`;
  track(current);
  for (const c of cases) {
    const f = frameAt(c, t);
    c.show(f);
    const row = c.data.frames.row[f];
    const area = c.data.series.spread_area_m2[row];
    const z = c.data.series.com_z_m[row];
    c.areaCell.dataset.value = String(area);
    c.areaCell.dataset.row = String(row);
    c.areaCell.textContent = area.toFixed(2);
    c.distanceCell.dataset.value = String(z);
    c.distanceCell.textContent = z.toFixed(2);
  }
  cursor.setAttribute('x1', chartX(t));
  cursor.setAttribute('x2', chartX(t));
  requestRender();
}

// Viewports: the cases side by side (two columns from two cases on), one camera.
function layout() {
  const n = cases.length;
  const cols = n === 1 ? 1 : 2;
  return { cols, rows: Math.ceil(n / cols) };
}

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h, false);
  const { cols, rows } = layout();
  const vw = w / cols, vh = h / rows;
  camera.aspect = vw / vh;
  camera.updateProjectionMatrix();
  cases.forEach((c, k) => {
    c.material.resolution.set(vw, vh);
    c.label.style.left = `${(k % cols) * vw + 8}px`;
    c.label.style.top = `${Math.floor(k / cols) * vh + 8}px`;
  });
  drawChart();
  setFrame(current);
}

let pending = false;
function requestRender() {
  if (!pending) {
    pending = true;
    requestAnimationFrame(render);
  }
}

function render(now) {
  pending = false;
  if (playing) advance(now);
  const w = view.clientWidth, h = view.clientHeight;
  const { cols, rows } = layout();
  const vw = w / cols, vh = h / rows;
  cases.forEach((c, k) => {
    const x = (k % cols) * vw, y = h - (Math.floor(k / cols) + 1) * vh;
    renderer.setViewport(x, y, vw, vh);
    renderer.setScissor(x, y, vw, vh);
    renderer.render(c.scene, camera);
  });
  document.body.dataset.rendered = String(current);
  if (playing) requestRender();
}

// Play and pause, at the chosen speed (simulated seconds per second).
const play = document.getElementById('play');
const speed = document.getElementById('speed');
let playing = false;
let start = null;
function advance(now) {
  if (start === null) start = { now, t: clock[current] };
  const t = start.t + ((now - start.now) / 1000) * Number(speed.value);
  let i = current;
  while (i + 1 < clock.length && clock[i + 1] <= t) i++;
  if (i !== current) setFrame(i);
  if (i === clock.length - 1) setPlaying(false);
}
function setPlaying(on) {
  if (on && current === clock.length - 1) setFrame(0);
  playing = on;
  start = null;
  play.textContent = on ? 'Pause' : 'Play';
  if (on) requestRender();
}
play.addEventListener('click', () => setPlaying(!playing));
speed.addEventListener('change', () => { start = null; });
slider.addEventListener('input', () => { setPlaying(false); setFrame(Number(slider.value)); });
document.addEventListener('keydown', (e) => {
  // A focused control handles its own keys (space on the Play button clicks it).
  if (e.target instanceof HTMLSelectElement || e.target instanceof HTMLButtonElement) return;
  if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
  else if (e.key === 'ArrowRight' && e.target !== slider) setFrame(current + 1);
  else if (e.key === 'ArrowLeft' && e.target !== slider) setFrame(current - 1);
});
controls.addEventListener('change', requestRender);

// The point the camera looks at: the mean centre of the cases' nets at clock
// frame i. With "follow" on, the camera moves with it (keeping the user's angle
// and zoom); off, it stays where it is.
const follow = document.getElementById('follow');
function focus(i) {
  const p = new THREE.Vector3(), q = new THREE.Vector3();
  for (const c of cases) p.add(q.fromArray(c.centre, 3 * frameAt(c, clock[i])));
  return p.divideScalar(cases.length);
}
let focused = null;
function track(i) {
  const p = focus(i);
  if (focused && follow.checked) {
    const d = p.clone().sub(focused);
    camera.position.add(d);
    controls.target.add(d);
    controls.update();
  }
  focused = p;
}
follow.addEventListener('change', () => { focused = focus(current); });

// The first view: oblique, from the side and behind (launcher side), the largest
// net of the flight in frame.
{
  const reach = Math.max(...cases.map((c) => c.reach), 1);
  const centre = focus(0);
  focused = centre;
  const distance = (1.25 * reach) / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2));
  const az = THREE.MathUtils.degToRad(-55), el = THREE.MathUtils.degToRad(-20);
  const dir = new THREE.Vector3(Math.cos(az) * Math.cos(el), Math.sin(az) * Math.cos(el), Math.sin(el));
  camera.position.copy(centre).addScaledVector(dir, distance);
  camera.near = distance / 200;
  camera.far = distance * 50;
  camera.updateProjectionMatrix();
  controls.target.copy(centre);
  controls.update();
}

new ResizeObserver(resize).observe(view);
resize();
// Where world point v (a Vector3) of case k's view is on the canvas, in CSS pixels
// from its top left; project(k, i) for node i at the frame shown.
function projectPoint(k, v) {
  const { cols, rows } = layout();
  const vw = view.clientWidth / cols, vh = view.clientHeight / rows;
  camera.updateMatrixWorld(); // the camera may have moved since the last render
  const p = v.clone().project(camera);
  return { x: (k % cols) * vw + ((p.x + 1) / 2) * vw, y: Math.floor(k / cols) * vh + ((1 - p.y) / 2) * vh };
}
function project(k, i) {
  return projectPoint(k, cases[k].at(i));
}

// For a console (and the tests): the cases, the camera, the clock and projection.
window.netcastReplay = { cases, camera, controls, clock, setFrame, project, projectPoint, requestRender };
document.body.dataset.ready = '1';
