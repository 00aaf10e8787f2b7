/**
 * What every browser test uses: the station global-setup started (its address is the
 * tests' baseURL), the demo's truth, sessions of their own, the station's REST API,
 * reading the map canvas's pixels, and screenshots kept as test artifacts.
 */
import { mkdirSync } from 'node:fs';
import path from 'node:path';
import { type APIRequestContext, expect, type Locator, type Page, test as base, type TestInfo } from '@playwright/test';
import { feedDemoSession, type TruthVictim } from './station';

export { expect };

function required(name: string): string {
  const value = process.env[name];
  if (!value) throw new Error(`${name} is not set: run the tests with \`npx playwright test\` (global-setup.ts sets it)`);
  return value;
}

/** The demo station's address. */
export const stationUrl = (): string => required('EARSHOT_E2E_URL');
/** Where the tests' stations keep their databases and logs. */
export const tmpDir = (): string => required('EARSHOT_E2E_TMP');
/** The demo's simulated victims. */
export const truth = (): TruthVictim[] => JSON.parse(required('EARSHOT_E2E_TRUTH')) as TruthVictim[];

/** The demo mission's session: the one the `earshot demo` robot creates. */
export const DEMO_SESSION_NAME = 'demo arena';

export interface Victim {
  id: number;
  status: 'candidate' | 'confirmed' | 'rejected';
  x_m: number;
  y_m: number;
  confidence: number;
}

interface Fixtures {
  /** The id of the demo's own session on the demo station (waits for the robot to make it). */
  demoSession: number;
}

export const test = base.extend<Fixtures>({
  baseURL: async ({}, use) => {
    await use(stationUrl());
  },
  demoSession: async ({ request }, use) => {
    let id: number | undefined;
    await expect
      .poll(
        async () => {
          const { sessions } = (await (await request.get('/api/sessions')).json()) as { sessions: { id: number; name: string }[] };
          id = sessions.find((s) => s.name === DEMO_SESSION_NAME)?.id;
          return id;
        },
        { message: `the demo robot never created its session "${DEMO_SESSION_NAME}"`, timeout: 60_000 },
      )
      .toBeDefined();
    await use(id!);
  },
});

/** A session of the test's own on the demo station, fed the demo robot's whole route. */
export async function ownDemoSession(name: string, url = stationUrl()): Promise<number> {
  return feedDemoSession(url, name);
}

export async function victimsOf(request: APIRequestContext, sid: number, base = ''): Promise<Victim[]> {
  const response = await request.get(`${base}/api/sessions/${sid}/victims`);
  expect(response.ok(), `GET /api/sessions/${sid}/victims: ${response.status()}`).toBe(true);
  return ((await response.json()) as { victims: Victim[] }).victims;
}

export async function statusOf(request: APIRequestContext, sid: number, vid: number, base = ''): Promise<string | undefined> {
  return (await victimsOf(request, sid, base)).find((v) => v.id === vid)?.status;
}

/** Distance from a point to the nearest simulated victim, m. */
export function nearestTruth(x_m: number, y_m: number, victims = truth()): { name: string; distance_m: number } {
  let best = { name: '', distance_m: Infinity };
  for (const v of victims) {
    const d = Math.hypot(v.x_m - x_m, v.y_m - y_m);
    if (d < best.distance_m) best = { name: v.name, distance_m: d };
  }
  return best;
}

// ---- The console page -----------------------------------------------------------------

/** Open a session's console page and wait until the stream is live. */
export async function openSession(page: Page, sid: number, base = ''): Promise<void> {
  await page.goto(`${base}/#/sessions/${sid}`);
  await expect(connection(page), 'the console never went live').toHaveText('Live', { timeout: 60_000 });
}

export const connection = (page: Page): Locator => page.getByRole('status', { name: 'Connection' });
export const mapCanvas = (page: Page): Locator => page.getByTestId('map-canvas');
export const victimList = (page: Page): Locator => page.getByRole('list', { name: 'Victims by confidence' });
export const victimRow = (page: Page, vid: number): Locator => victimList(page).locator(`li[data-victim-id="${vid}"]`);

export interface ListedVictim {
  id: number;
  x_m: number;
  y_m: number;
  text: string;
}

/** The victims the list shows, in its order, with the position each row writes. */
export async function listedVictims(page: Page): Promise<ListedVictim[]> {
  const rows = victimList(page).getByRole('listitem');
  const listed: ListedVictim[] = [];
  for (const row of await rows.all()) {
    const text = (await row.textContent()) ?? '';
    const id = Number(await row.getAttribute('data-victim-id'));
    const at = /\((-?\d+(?:\.\d+)?), (-?\d+(?:\.\d+)?)\) m/.exec(text);
    if (at) listed.push({ id, x_m: Number(at[1]), y_m: Number(at[2]), text });
  }
  return listed;
}

// ---- The map canvas's pixels ----------------------------------------------------------

export interface PixelCounts {
  width: number;
  height: number;
  /** Pixels of the map's background colour, #0b0f14. */
  background: number;
  /** Pixels in the heat scale's positive colours (yellow to red) over the map. */
  warm: number;
}

/**
 * Count the canvas's pixels. Warm ones are the positive heat scale (yellow → red, over
 * the dark map): red well above blue and green not above red. None of the other layers
 * draws such colours (LADAR greys and blue-greys, violet robots, light-blue rays).
 */
export async function pixelCounts(page: Page): Promise<PixelCounts> {
  return mapCanvas(page).evaluate((canvas: HTMLCanvasElement) => {
    const context = canvas.getContext('2d');
    if (context === null) throw new Error('the map canvas has no 2D context');
    const { data } = context.getImageData(0, 0, canvas.width, canvas.height);
    let background = 0;
    let warm = 0;
    for (let i = 0; i < data.length; i += 4) {
      const r = data[i]!;
      const g = data[i + 1]!;
      const b = data[i + 2]!;
      if (r === 0x0b && g === 0x0f && b === 0x14) background += 1;
      else if (r - b > 20 && g <= r + 8) warm += 1;
    }
    return { width: canvas.width, height: canvas.height, background, warm };
  });
}

/** Keep the canvas's current pixels in the page under `name`. */
export async function keepFrame(page: Page, name: string): Promise<void> {
  await mapCanvas(page).evaluate((canvas: HTMLCanvasElement, key: string) => {
    const holder = window as unknown as { __e2eFrames?: Record<string, ImageData> };
    holder.__e2eFrames ??= {};
    holder.__e2eFrames[key] = canvas.getContext('2d')!.getImageData(0, 0, canvas.width, canvas.height);
  }, name);
}

/** How many of the canvas's pixels differ now from the frame kept as `name`. */
export async function pixelsChangedSince(page: Page, name: string): Promise<number> {
  return mapCanvas(page).evaluate((canvas: HTMLCanvasElement, key: string) => {
    const kept = (window as unknown as { __e2eFrames?: Record<string, ImageData> }).__e2eFrames?.[key];
    if (kept === undefined) throw new Error(`no frame kept as ${key}`);
    const now = canvas.getContext('2d')!.getImageData(0, 0, canvas.width, canvas.height);
    if (now.width !== kept.width || now.height !== kept.height) return now.width * now.height;
    let changed = 0;
    for (let i = 0; i < now.data.length; i += 4) {
      if (
        now.data[i] !== kept.data[i] ||
        now.data[i + 1] !== kept.data[i + 1] ||
        now.data[i + 2] !== kept.data[i + 2]
      ) {
        changed += 1;
      }
    }
    return changed;
  }, name);
}

/** The heat legend's range, as its accessible name gives it ("Sound evidence from a to b"). */
export async function legendRange(page: Page): Promise<[number, number]> {
  const label = (await page.getByRole('figure', { name: /Sound evidence from/ }).getAttribute('aria-label')) ?? '';
  const match = /from (\S+) to (\S+)$/.exec(label);
  if (!match) throw new Error(`the heat legend's name is ${JSON.stringify(label)}`);
  return [Number(match[1]), Number(match[2])];
}

// ---- Artifacts -------------------------------------------------------------------------

/** Save a screenshot of the page as test-results/screenshots/NAME.png and attach it. */
export async function screenshot(page: Page, testInfo: TestInfo, name: string): Promise<string> {
  const directory = path.join(testInfo.project.outputDir, 'screenshots');
  mkdirSync(directory, { recursive: true });
  const file = path.join(directory, `${name}.png`);
  await page.screenshot({ path: file });
  await testInfo.attach(name, { path: file, contentType: 'image/png' });
  return file;
}
