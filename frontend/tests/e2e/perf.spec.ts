/**
 * Large missions stay smooth: a 1000 × 1000-cell grid (a 50 × 50 m LADAR map at 5 cm),
 * observations streamed in while the console is open. Prints (and writes to
 * test-results/perf.json) the draw times, the frame intervals while panning and zooming,
 * and the time to apply each binary frame. Timings are reported, not asserted tightly:
 * the machines are noisy.
 */
import { writeFileSync } from 'node:fs';
import path from 'node:path';
import type { Page } from '@playwright/test';
import { expect, mapCanvas, openSession, screenshot, test } from './support/fixtures';

const CELLS = 1000;
const CELL_M = 0.05;
const SIZE_M = CELLS * CELL_M;
const SAMPLE_RATE_HZ = 48000;
const SPEED_OF_SOUND_M_S = 343;
const MICS_M: [[number, number], [number, number]] = [
  [0, 0.1],
  [0, -0.1],
];
/** The pair's largest integer lag: round(spacing · fs / c); evidence has 2K + 1 values. */
const MAX_LAG = Math.round((0.2 * SAMPLE_RATE_HZ) / SPEED_OF_SOUND_M_S);
const SOURCES_M: [number, number][] = [
  [18, 31],
  [34, 14],
];
const STOPS_PER_SIDE = 7;
const WINDOWS_PER_STOP = 4;

/** A 50 × 50 m arena: free inside, walls around and across, as a binary PGM. */
function arenaPgm(): Buffer {
  const header = Buffer.from(`P5\n${CELLS} ${CELLS}\n255\n`, 'latin1');
  const pixels = Buffer.alloc(CELLS * CELLS, 254);
  const wall = (r0: number, r1: number, c0: number, c1: number) => {
    for (let r = r0; r < r1; r += 1) pixels.fill(0, r * CELLS + c0, r * CELLS + c1);
  };
  wall(0, 6, 0, CELLS);
  wall(CELLS - 6, CELLS, 0, CELLS);
  wall(0, CELLS, 0, 6);
  wall(0, CELLS, CELLS - 6, CELLS);
  wall(330, 336, 0, 600);
  wall(660, 666, 400, CELLS);
  wall(0, 250, 500, 506);
  return Buffer.concat([header, pixels]);
}

const MAP_YAML = [
  'image: perf.pgm',
  `resolution: ${CELL_M}`,
  'origin: [0.0, 0.0, 0.0]',
  'negate: 0',
  'occupied_thresh: 0.65',
  'free_thresh: 0.196',
  'mode: trinary',
  '',
].join('\n');

interface Stop {
  t_s: number;
  x_m: number;
  y_m: number;
  yaw_rad: number;
}

function stops(): Stop[] {
  const out: Stop[] = [];
  const step = (SIZE_M - 10) / (STOPS_PER_SIDE - 1);
  for (let j = 0; j < STOPS_PER_SIDE; j += 1) {
    for (let i = 0; i < STOPS_PER_SIDE; i += 1) {
      const column = j % 2 === 0 ? i : STOPS_PER_SIDE - 1 - i; // a lawnmower route
      out.push({ t_s: out.length * 4, x_m: 5 + column * step, y_m: 5 + j * step, yaw_rad: (out.length * 0.7) % (2 * Math.PI) });
    }
  }
  return out;
}

/** The lag (samples, mic 1 after mic 0) of a source heard from a stop. */
function lagOf(stop: Stop, [sx, sy]: [number, number]): number {
  const at = ([mx, my]: [number, number]): [number, number] => [
    stop.x_m + mx * Math.cos(stop.yaw_rad) - my * Math.sin(stop.yaw_rad),
    stop.y_m + mx * Math.sin(stop.yaw_rad) + my * Math.cos(stop.yaw_rad),
  ];
  const [x0, y0] = at(MICS_M[0]);
  const [x1, y1] = at(MICS_M[1]);
  return ((Math.hypot(sx - x1, sy - y1) - Math.hypot(sx - x0, sy - y0)) * SAMPLE_RATE_HZ) / SPEED_OF_SOUND_M_S;
}

/** What a window at a stop says: a correlation peak at each source's lag. */
function observation(stop: Stop, window: number) {
  const lags = SOURCES_M.map((s) => lagOf(stop, s));
  const evidence = Array.from({ length: 2 * MAX_LAG + 1 }, (_, i) => {
    const k = i - MAX_LAG;
    return Math.min(1, 0.02 + lags.reduce((sum, lag) => sum + 0.8 * Math.exp(-((k - lag) ** 2) / 2), 0));
  });
  return {
    t_s: stop.t_s + 0.25 + window * 0.5,
    duration_s: 0.5,
    energy_dbfs: -30,
    evidence,
    noise_deviation: 0.05,
    peaks: lags.map((lag) => ({ lag_samples: lag, score: 0.8 })),
  };
}

/** Record each binary frame's kind and size as the page receives it (before the console). */
async function instrumentFrames(page: Page): Promise<void> {
  await page.addInitScript(() => {
    const holder = window as unknown as { __e2eBinary: { kind: number; cells: number; bytes: number }[] };
    holder.__e2eBinary = [];
    const property = Object.getOwnPropertyDescriptor(WebSocket.prototype, 'onmessage')!;
    Object.defineProperty(WebSocket.prototype, 'onmessage', {
      configurable: true,
      get() {
        return property.get!.call(this) as ((event: MessageEvent) => void) | null;
      },
      set(handler: ((event: MessageEvent) => void) | null) {
        property.set!.call(
          this,
          handler === null
            ? null
            : function (this: WebSocket, event: MessageEvent) {
                if (event.data instanceof ArrayBuffer && event.data.byteLength >= 28) {
                  const view = new DataView(event.data);
                  holder.__e2eBinary.push({
                    kind: view.getUint8(5),
                    cells: view.getUint32(20, true) * view.getUint32(24, true),
                    bytes: event.data.byteLength,
                  });
                }
                handler.call(this, event);
              },
        );
      },
    });
  });
}

interface Stats {
  n: number;
  p50: number;
  p95: number;
  max: number;
}

function stats(values: number[]): Stats {
  const sorted = [...values].sort((a, b) => a - b);
  const at = (q: number) => sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))] ?? NaN;
  const round = (v: number) => Math.round(v * 100) / 100;
  return { n: sorted.length, p50: round(at(0.5)), p95: round(at(0.95)), max: round(sorted[sorted.length - 1] ?? NaN) };
}

/** Run `gesture` while recording requestAnimationFrame times and the console's draws. */
async function measureGesture(page: Page, gesture: () => Promise<void>): Promise<{ intervals: number[]; draws: number[]; seconds: number }> {
  await page.evaluate(() => {
    performance.clearMeasures('earshot:draw');
    // One recorder at a time: a new one ends the one before (its last callback may be pending).
    const holder = window as unknown as { __e2eRaf: number[]; __e2eRafOn?: number };
    const recorder = (holder.__e2eRafOn ?? 0) + 1;
    holder.__e2eRaf = [];
    holder.__e2eRafOn = recorder;
    const loop = (t: number) => {
      if (holder.__e2eRafOn !== recorder) return;
      holder.__e2eRaf.push(t);
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  });
  const started = Date.now();
  await gesture();
  const seconds = (Date.now() - started) / 1000;
  return page.evaluate((s) => {
    const holder = window as unknown as { __e2eRaf: number[]; __e2eRafOn?: number };
    holder.__e2eRafOn = (holder.__e2eRafOn ?? 0) + 1;
    const times = holder.__e2eRaf;
    return {
      intervals: times.slice(1).map((t, i) => t - times[i]!),
      draws: performance.getEntriesByName('earshot:draw').map((e) => e.duration),
      seconds: s,
    };
  }, seconds);
}

test('performance: a 1000 × 1000-cell grid pans, zooms and applies deltas', async ({ page, request }, testInfo) => {
  test.setTimeout(240_000);
  const created = await request.post('/api/sessions', { data: { name: 'e2e perf 1000×1000', settings: {} } });
  expect(created.status(), await created.text()).toBe(201);
  const sid = ((await created.json()) as { id: number }).id;
  const base = `/api/sessions/${sid}`;

  const map = await request.put(`${base}/map`, {
    multipart: {
      yaml: { name: 'perf.yaml', mimeType: 'application/x-yaml', buffer: Buffer.from(MAP_YAML) },
      image: { name: 'perf.pgm', mimeType: 'image/x-portable-graymap', buffer: arenaPgm() },
    },
  });
  expect(map.ok(), `PUT ${base}/map: ${await map.text()}`).toBe(true);
  // The map's extent becomes the grid once the station has re-fused onto it.
  const gridOf = async () => ((await (await request.get(base)).json()) as { grid: { width: number; height: number } }).grid;
  await expect
    .poll(async () => { const g = await gridOf(); return g.width * g.height; }, { message: 'the grid never grew to the map', timeout: 60_000 })
    .toBeGreaterThanOrEqual(CELLS * CELLS);
  const grid = await gridOf();

  const robot = `${base}/robots/r1`;
  const registered = await request.put(robot, { data: { mics_m: MICS_M } });
  expect(registered.ok(), await registered.text()).toBe(true);
  const route = stops();
  const poses = route.flatMap((s) => [s, { ...s, t_s: s.t_s + 2 }]).map(({ t_s, x_m, y_m, yaw_rad }) => ({ t_s, x_m, y_m, yaw_rad }));
  const posed = await request.post(`${robot}/poses`, { data: { seq: 0, poses } });
  expect(posed.ok(), await posed.text()).toBe(true);

  // Open the console on the whole grid: hello, then the snapshot's million cells.
  await instrumentFrames(page);
  const opening = Date.now();
  await openSession(page, sid);
  const liveMs = Date.now() - opening;
  const snapshot = await page.evaluate(() => {
    const holder = window as unknown as { __e2eBinary: { kind: number; cells: number; bytes: number }[] };
    const frames = performance.getEntriesByName('earshot:frame').map((e) => e.duration);
    const sent = holder.__e2eBinary;
    holder.__e2eBinary = [];
    performance.clearMeasures('earshot:frame');
    return { frames, cells: sent.reduce((sum, f) => sum + f.cells, 0), bytes: sent.reduce((sum, f) => sum + f.bytes, 0) };
  });

  // Stream the observations in, one batch per stop: each re-fused rectangle is a delta.
  let seq = 1;
  for (const stop of route) {
    const batch = {
      seq: seq++,
      sample_rate_hz: SAMPLE_RATE_HZ,
      speed_of_sound_m_s: SPEED_OF_SOUND_M_S,
      observations: Array.from({ length: WINDOWS_PER_STOP }, (_, w) => observation(stop, w)),
    };
    const answer = await request.post(`${robot}/observations`, { data: batch });
    expect(answer.ok(), `observations ${batch.seq}: ${await answer.text()}`).toBe(true);
  }
  const total = route.length * WINDOWS_PER_STOP;
  await expect
    .poll(async () => ((await (await request.get(base)).json()) as { fusion: { readings_fused: number } }).fusion.readings_fused, {
      message: `the station never fused the ${total} readings`,
      timeout: 60_000,
    })
    .toBeGreaterThan(0);
  // The page has taken every frame once their count stops growing.
  let seen = -1;
  await expect
    .poll(
      async () => {
        const now = await page.evaluate(() => performance.getEntriesByName('earshot:frame').length);
        const settled = now === seen && now > 0;
        seen = now;
        return settled;
      },
      { message: 'the console received no delta', timeout: 60_000, intervals: [1000] },
    )
    .toBe(true);
  const deltas = await page.evaluate(() => {
    const holder = window as unknown as { __e2eBinary: { kind: number; cells: number; bytes: number }[] };
    const times = performance.getEntriesByName('earshot:frame').map((e) => e.duration);
    return holder.__e2eBinary.map((f, i) => ({ ...f, ms: times[i] ?? NaN }));
  });
  const deltaFrames = deltas.filter((f) => f.kind === 2);
  expect(deltaFrames.length, 'no delta frame reached the console').toBeGreaterThan(0);
  await expect(page.getByRole('status', { name: 'Connection' })).toHaveText('Live');

  // Pan: drag across the map and back.
  const box = (await mapCanvas(page).boundingBox())!;
  const cx = box.x + box.width / 2;
  const cy = box.y + box.height / 2;
  const pan = await measureGesture(page, async () => {
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    await page.mouse.move(cx + 250, cy + 150, { steps: 60 });
    await page.mouse.move(cx - 250, cy - 100, { steps: 90 });
    await page.mouse.move(cx, cy, { steps: 60 });
    await page.mouse.up();
  });
  // Zoom: wheel in, then out, about the centre.
  const zoom = await measureGesture(page, async () => {
    await page.mouse.move(cx, cy);
    for (let i = 0; i < 25; i += 1) await page.mouse.wheel(0, -120);
    for (let i = 0; i < 25; i += 1) await page.mouse.wheel(0, 120);
  });
  expect(pan.draws.length, 'the map did not redraw while panning').toBeGreaterThan(5);
  expect(zoom.draws.length, 'the map did not redraw while zooming').toBeGreaterThan(5);

  await page.getByRole('button', { name: 'Fit to map' }).click();
  await screenshot(page, testInfo, 'large-grid-1000x1000');

  const fps = (intervals: number[]) => Math.round((1000 / (stats(intervals).p50 || NaN)) * 10) / 10;
  const figures = {
    grid: { width: grid.width, height: grid.height, cells: grid.width * grid.height, cell_m: CELL_M },
    open: { live_ms: liveMs, snapshot_frames: snapshot.frames.length, snapshot_cells: snapshot.cells, snapshot_bytes: snapshot.bytes, snapshot_apply_ms: stats(snapshot.frames) },
    deltas: {
      frames: deltaFrames.length,
      cells: stats(deltaFrames.map((f) => f.cells)),
      apply_ms: stats(deltaFrames.map((f) => f.ms)),
      other_frames: deltas.length - deltaFrames.length,
    },
    pan: { seconds: pan.seconds, draws: pan.draws.length, draw_ms: stats(pan.draws), frame_interval_ms: stats(pan.intervals), fps_p50: fps(pan.intervals) },
    zoom: { seconds: zoom.seconds, draws: zoom.draws.length, draw_ms: stats(zoom.draws), frame_interval_ms: stats(zoom.intervals), fps_p50: fps(zoom.intervals) },
  };
  const s = (x: Stats) => `p50 ${x.p50} · p95 ${x.p95} · max ${x.max} (n ${x.n})`;
  console.log(
    [
      `perf: grid ${grid.width} × ${grid.height} cells (${figures.grid.cells.toLocaleString('en')}) at ${CELL_M} m`,
      `  open: live in ${liveMs} ms; snapshot ${snapshot.frames.length} frames, ${(snapshot.bytes / 1e6).toFixed(1)} MB, apply ms ${s(figures.open.snapshot_apply_ms)}`,
      `  deltas: ${deltaFrames.length} frames, cells ${s(figures.deltas.cells)}`,
      `  delta apply ms: ${s(figures.deltas.apply_ms)}`,
      `  pan:  draw ms ${s(figures.pan.draw_ms)}; frame interval ms ${s(figures.pan.frame_interval_ms)} → ${figures.pan.fps_p50} fps`,
      `  zoom: draw ms ${s(figures.zoom.draw_ms)}; frame interval ms ${s(figures.zoom.frame_interval_ms)} → ${figures.zoom.fps_p50} fps`,
    ].join('\n'),
  );
  const out = path.join(testInfo.project.outputDir, 'perf.json');
  writeFileSync(out, `${JSON.stringify({ measured_at: new Date().toISOString(), ...figures }, null, 2)}\n`);
  await testInfo.attach('perf.json', { path: out, contentType: 'application/json' });
});
