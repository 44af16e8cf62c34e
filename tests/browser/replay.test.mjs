// replay.html in a real browser: Debian's Chromium, headless, driven by
// playwright-core. scripts/test-browser writes the pages (netcast run and netcast
// paper) and runs this file with `node --test`:
//   REPLAY_RUN    folder of a `netcast run` (replay.html, timeseries.csv)
//   REPLAY_PAPER  folder of a `netcast paper` (replay.html, CASE/timeseries.csv)
//   REPLAY_TARGET folder of the page with a target body (netcast-io's example replay_target)
//   REPLAY_SHOTS  (optional) folder for the screenshots of the first and last frames
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const RUN = process.env.REPLAY_RUN;
const PAPER = process.env.REPLAY_PAPER;
const TARGET = process.env.REPLAY_TARGET;
const SHOTS = process.env.REPLAY_SHOTS;
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
assert.ok(RUN && PAPER && TARGET, 'REPLAY_RUN, REPLAY_PAPER and REPLAY_TARGET name the output folders (scripts/test-browser sets them)');

// The closed network here refuses Chromium's background connections: switch them
// off. WebGL runs on SwiftShader (software), as there is no GPU.
const ARGS = [
  '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];
const VIEWPORT = { width: 1400, height: 900 };
const PAPER_LIMIT_BYTES = 10 * 1000 * 1000;

let context;
let profile;
before(async () => {
  profile = fs.mkdtempSync(path.join(os.tmpdir(), 'netcast-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM, headless: true, args: ARGS, viewport: VIEWPORT,
  });
});
after(async () => {
  await context?.close();
  fs.rmSync(profile, { recursive: true, force: true });
});

function readCsv(file) {
  const [head, ...lines] = fs.readFileSync(file, 'utf8').trim().split('\n');
  const cols = head.split(',');
  return lines.map((l) => Object.fromEntries(l.split(',').map((v, i) => [cols[i], v])));
}

// Opens a page from disk; records console errors, page errors and every request.
async function open(dir) {
  const page = await context.newPage();
  const problems = [];
  const requests = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url().slice(0, 80)}`));
  page.on('request', (r) => requests.push(r.url()));
  const url = pathToFileURL(path.join(dir, 'replay.html')).href;
  await page.goto(url);
  await page.waitForSelector('body[data-ready="1"]', { timeout: 60000 });
  return { page, problems, requests, url };
}

async function frameCount(page) {
  return Number(await page.locator('#slider').getAttribute('max')) + 1;
}

// Moves the slider as a user does and waits until that frame has been drawn.
async function showFrame(page, f) {
  await page.locator('#slider').fill(String(f));
  await page.waitForFunction((k) => document.body.dataset.rendered === String(k), f);
}

// A screenshot of the canvas (PNG, base64); with `file`, one of the whole page too.
async function shot(page, file) {
  if (file) await page.screenshot({ path: file });
  return (await page.locator('#view canvas').screenshot()).toString('base64');
}

// Measures a screenshot in the browser (its own PNG decoder), in a blank page:
// distinct colours, pixels that are not background, pixels in saturated colours;
// the pixels that differ from a second screenshot `other`; and the pixels that
// are not background in a box of half-width 3 px around `at`.
async function measure(png, other, at) {
  const decoder = await context.newPage();
  const result = await decoder.evaluate(async ([a, b, at]) => {
    const read = async (b64) => {
      const img = new Image();
      img.src = `data:image/png;base64,${b64}`;
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width; c.height = img.height;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      return g.getImageData(0, 0, img.width, img.height);
    };
    const A = await read(a);
    const d = A.data;
    const colours = new Set();
    let ink = 0, saturated = 0;
    const isInk = (i) => d[i] < 235 || d[i + 1] < 235 || d[i + 2] < 235;
    for (let i = 0; i < d.length; i += 4) {
      colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
      if (isInk(i)) ink++;
      if (Math.max(d[i], d[i + 1], d[i + 2]) - Math.min(d[i], d[i + 1], d[i + 2]) > 120) saturated++;
    }
    let changed = null;
    if (b) {
      const e = (await read(b)).data;
      changed = 0;
      for (let i = 0; i < d.length; i += 4) {
        if (Math.abs(d[i] - e[i]) + Math.abs(d[i + 1] - e[i + 1]) + Math.abs(d[i + 2] - e[i + 2]) > 30) changed++;
      }
    }
    let near = null;
    if (at) {
      near = 0;
      for (let y = Math.round(at.y) - 3; y <= Math.round(at.y) + 3; y++) {
        for (let x = Math.round(at.x) - 3; x <= Math.round(at.x) + 3; x++) {
          if (x >= 0 && y >= 0 && x < A.width && y < A.height && isInk(4 * (y * A.width + x))) near++;
        }
      }
    }
    return { width: A.width, height: A.height, colours: colours.size, ink, saturated, changed, near };
  }, [png, other ?? null, at ?? null]);
  await decoder.close();
  return result;
}

test('the run page loads from file:// with no console error and asks for nothing outside the file', async () => {
  const { page, problems, requests, url } = await open(RUN);
  assert.match(url, /^file:\/\//);
  assert.deepEqual(problems, []);
  const outside = requests.filter((u) => !u.startsWith('file:') && !u.startsWith('data:'));
  assert.deepEqual(outside, [], 'no request but the file itself and its data: modules');
  assert.equal(await page.locator('#view canvas').count(), 1);
  assert.match(await page.title(), /netcast run/);
  await page.close();
});

test('the canvas is not blank: many colours, the net drawn in the colours of the tension map', async () => {
  const { page } = await open(RUN);
  const rows = readCsv(path.join(RUN, 'timeseries.csv'));
  // The frame of the largest spread area: the net wide open.
  const peak = rows.reduce((k, r, i) => (Number(r.spread_area_m2) > Number(rows[k].spread_area_m2) ? i : k), 0);
  await showFrame(page, peak);
  const s = await measure(await shot(page));
  console.log(`peak frame ${peak}: ${JSON.stringify(s)}`);
  assert.ok(s.colours >= 200, `distinct colours on the canvas: ${s.colours}`);
  assert.ok(s.ink >= 5000, `pixels that are not background: ${s.ink}`);
  assert.ok(s.saturated >= 1000, `pixels in the saturated colours of the tension map: ${s.saturated}`);
  await page.close();
});

test('moving the slider from the first frame to the last changes the picture', async () => {
  const { page } = await open(RUN);
  const last = (await frameCount(page)) - 1;
  assert.equal(last + 1, readCsv(path.join(RUN, 'timeseries.csv')).length, 'one frame per output row');
  await showFrame(page, 0);
  const first = await shot(page, SHOTS && path.join(SHOTS, 'replay_first.png'));
  assert.equal(await page.locator('#time').getAttribute('data-value'), '0');
  await showFrame(page, last);
  const end = await shot(page, SHOTS && path.join(SHOTS, 'replay_last.png'));
  const m = await measure(first, end);
  console.log(`first to last frame: ${JSON.stringify(m)}`);
  assert.ok(m.changed > 0.01 * m.width * m.height, `pixels changed: ${m.changed} of ${m.width * m.height}`);
  await page.close();
});

test('the area, time and distance shown at a chosen frame are those of timeseries.csv', async () => {
  const { page } = await open(RUN);
  const rows = readCsv(path.join(RUN, 'timeseries.csv'));
  for (const f of [137, 0, rows.length - 1]) {
    await showFrame(page, f);
    const area = page.locator('#readouts tbody tr .area');
    assert.equal(Number(await area.getAttribute('data-value')), Number(rows[f].spread_area_m2), `frame ${f}`);
    assert.equal(await area.innerText(), Number(rows[f].spread_area_m2).toFixed(2), `frame ${f}: the area shown`);
    const z = page.locator('#readouts tbody tr .distance');
    assert.equal(Number(await z.getAttribute('data-value')), Number(rows[f].com_z_m));
    assert.equal(await z.innerText(), Number(rows[f].com_z_m).toFixed(2));
    assert.equal(Number(await page.locator('#time').getAttribute('data-value')), Number(rows[f].t_s));
    assert.equal(await page.locator('#time').innerText(), `t = ${Number(rows[f].t_s).toFixed(2)} s`);
  }
  await page.close();
});

test('the whole tether is drawn at the last frame (every segment, not those of the first frame alone)', async () => {
  const { page } = await open(RUN);
  const last = (await frameCount(page)) - 1;
  await showFrame(page, last);
  // Stand back so that the launcher and the net are both in view.
  const probe = await page.evaluate(() => {
    const r = window.netcastReplay;
    const c = r.cases[0];
    const d = c.data;
    document.getElementById('follow').checked = false;
    const released = d.frames.released[c.frame()];
    // Tether node t_k has release rank k; take the one halfway out.
    const mid = d.rank.indexOf(Math.max(2, Math.floor((released + 1) / 2)));
    r.camera.position.set(80, -80, 30);
    r.controls.target.set(0, 0, 25);
    r.camera.far = 1000;
    r.camera.updateProjectionMatrix();
    r.controls.update();
    return { mid, released };
  });
  assert.ok(probe.released > 10, `tether nodes out at the end: ${probe.released}`);
  await page.waitForTimeout(200);
  const at = await page.evaluate((i) => window.netcastReplay.project(0, i), probe.mid);
  const { near: ink } = await measure(await shot(page), null, at);
  console.log(`tether middle node ${probe.mid} at ${JSON.stringify(at)}: ${ink} pixels`);
  assert.ok(ink >= 3, `pixels of the tether around its middle node at (${at.x.toFixed(0)}, ${at.y.toFixed(0)}): ${ink}`);
  await page.close();
});

test('play runs the clock at the chosen speed and pause stops it', async () => {
  const { page } = await open(RUN);
  await page.selectOption('#speed', '1');
  await page.click('#play');
  await page.waitForFunction(() => Number(document.getElementById('time').dataset.value) >= 0.3);
  await page.click('#play');
  const stopped = Number(await page.locator('#time').getAttribute('data-value'));
  assert.ok(stopped >= 0.3 && stopped < 5, `time after playing: ${stopped}`);
  await page.waitForTimeout(400);
  assert.equal(Number(await page.locator('#time').getAttribute('data-value')), stopped, 'paused');
  assert.equal(await page.locator('#play').innerText(), 'Play');
  await page.close();
});

test('the paper page shows its four cases on one clock, each with its own time series, under 10 MB', async () => {
  const size = fs.statSync(path.join(PAPER, 'replay.html')).size;
  assert.ok(size < PAPER_LIMIT_BYTES, `paper replay.html: ${size} bytes`);
  const { page, problems } = await open(PAPER);
  assert.deepEqual(problems, []);
  const names = await page.locator('#readouts tbody tr td:first-child').allInnerTexts();
  assert.deepEqual(names.map((s) => s.trim()), ['no-control', 'belts', 'brake', 'both']);
  assert.equal(await page.locator('#view .label').count(), 4);
  if (SHOTS) {
    await showFrame(page, 0);
    await page.screenshot({ path: path.join(SHOTS, 'replay_paper_first.png') });
    await showFrame(page, (await frameCount(page)) - 1);
    await page.screenshot({ path: path.join(SHOTS, 'replay_paper_last.png') });
  }
  const f = 250;
  await showFrame(page, f);
  const cells = page.locator('#readouts tbody tr .area');
  for (const [k, name] of names.entries()) {
    const rows = readCsv(path.join(PAPER, name.trim(), 'timeseries.csv'));
    assert.equal(Number(await cells.nth(k).getAttribute('data-value')), Number(rows[f].spread_area_m2), name);
  }
  const s = await measure(await shot(page));
  assert.ok(s.colours >= 200 && s.saturated >= 1000, `paper canvas: ${JSON.stringify(s)}`);
  await page.close();
});

test('a case with a target body draws it where its pose puts it, frame by frame', async () => {
  const { page, problems } = await open(TARGET);
  assert.deepEqual(problems, []);
  const last = (await frameCount(page)) - 1;
  for (const f of [0, last]) {
    await showFrame(page, f);
    const t = await page.evaluate((k) => {
      const r = window.netcastReplay;
      const c = r.cases[0];
      const mesh = c.scene.getObjectByName('target');
      const pose = c.data.target.poses[k];
      // Look at the target from the side, 12 m away, so it fills the middle of the view.
      document.getElementById('follow').checked = false;
      r.controls.target.copy(mesh.position);
      r.camera.position.set(mesh.position.x + 12, mesh.position.y, mesh.position.z);
      r.controls.update();
      r.requestRender();
      return {
        shape: c.data.target.shape,
        at: mesh.position.toArray(),
        quaternion: mesh.quaternion.toArray(),
        pose,
        screen: r.projectPoint(0, mesh.position),
      };
    }, f);
    assert.equal(t.shape, 'sphere');
    assert.deepEqual(t.at, t.pose.slice(0, 3), `frame ${f}: the target's position is its pose's`);
    assert.deepEqual(t.quaternion, t.pose.slice(3, 7), `frame ${f}: and its orientation`);
    await page.waitForTimeout(200);
    const { near } = await measure(await shot(page), null, t.screen);
    assert.equal(near, 49, `frame ${f}: the target fills the 7 x 7 px around its centre on the canvas`);
  }
  await page.close();
});
