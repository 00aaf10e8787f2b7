/**
 * The rest of what an operator does: the victim sheet (notes, signs of life), a victim
 * added by hand at a clicked map spot, and the sessions page (create one, import a
 * session bundle). Each change is checked at the station's API, not on the page.
 */
import { execFileSync } from 'node:child_process';
import { cpSync, readdirSync, readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import {
  connection,
  expect,
  listedVictims,
  mapCanvas,
  openSession,
  ownDemoSession,
  screenshot,
  test,
  victimsOf,
} from './support/fixtures';

interface SheetVictim {
  id: number;
  status: string;
  x_m: number;
  y_m: number;
  notes: string;
  located?: boolean;
  signs_of_life: Record<string, boolean | null>;
}

async function sheetVictims(request: Parameters<typeof victimsOf>[0], sid: number): Promise<SheetVictim[]> {
  return (await victimsOf(request, sid)) as unknown as SheetVictim[];
}

test('the victim sheet saves notes and signs of life at the station', async ({ page, request }, testInfo) => {
  test.setTimeout(180_000);
  const sid = await ownDemoSession('e2e sheet');
  await openSession(page, sid);
  const [first] = await listedVictims(page);
  if (first === undefined) throw new Error('the demo route left no candidate');
  await page.getByRole('button', { name: `Victim sheet of victim ${first.id}` }).click();
  const sheet = page.getByRole('region', { name: `Victim ${first.id}` });
  await expect(sheet).toBeVisible();
  await sheet.getByRole('checkbox', { name: 'Heat' }).check();
  await sheet.getByRole('checkbox', { name: 'CO₂' }).check();
  await sheet.getByRole('textbox', { name: 'Notes' }).fill('Tapping heard under the slab, north side; "=cmd" is text.');
  await sheet.getByRole('button', { name: 'Save notes' }).click();
  await expect
    .poll(async () => (await sheetVictims(request, sid)).find((v) => v.id === first.id), {
      message: `the station never stored the sheet of victim ${first.id}`,
    })
    .toMatchObject({
      notes: 'Tapping heard under the slab, north side; "=cmd" is text.',
      signs_of_life: { heat: true, co2: true, sound: true },
    });
  await expect(sheet.getByRole('checkbox', { name: 'Heat' })).toBeChecked();
  await screenshot(page, testInfo, 'victim-sheet');
  await page.reload();
  await expect(connection(page)).toHaveText('Live', { timeout: 60_000 });
  await page.getByRole('button', { name: `Victim sheet of victim ${first.id}` }).click();
  await expect(page.getByRole('region', { name: `Victim ${first.id}` }).getByRole('checkbox', { name: 'Heat' })).toBeChecked();
});

test('a click on an empty spot of the map adds a victim by hand', async ({ page, request }) => {
  test.setTimeout(180_000);
  const sid = await ownDemoSession('e2e by hand');
  await openSession(page, sid);
  const before = await sheetVictims(request, sid);
  const box = await mapCanvas(page).boundingBox();
  if (box === null) throw new Error('the map canvas is not on screen');
  // A spot inside the arena at least 1.5 m from every victim, read off the cursor readout.
  let spot: { x: number; y: number; x_m: number; y_m: number } | null = null;
  for (const [fx, fy] of [
    [0.5, 0.75],
    [0.3, 0.6],
    [0.7, 0.45],
    [0.4, 0.3],
    [0.65, 0.7],
  ] as const) {
    const x = box.x + fx * box.width;
    const y = box.y + fy * box.height;
    await page.mouse.move(x, y);
    const text = (await page.getByRole('status', { name: 'Cursor position' }).textContent()) ?? '';
    const at = /x (-?\d+\.\d+) m, y (-?\d+\.\d+) m/.exec(text);
    if (!at) continue;
    const [x_m, y_m] = [Number(at[1]), Number(at[2])];
    if (before.every((v) => Math.hypot(v.x_m - x_m, v.y_m - y_m) > 1.5)) {
      spot = { x, y, x_m, y_m };
      break;
    }
  }
  if (spot === null) throw new Error('no spot of the map is 1.5 m from every victim');
  await page.mouse.click(spot.x, spot.y);
  const dialog = page.getByRole('dialog', { name: 'Add a victim' });
  await expect(dialog).toBeVisible();
  await dialog.getByRole('button', { name: 'Add victim here' }).click();
  const where = spot;
  await expect
    .poll(
      async () =>
        (await sheetVictims(request, sid)).filter(
          (v) => !before.some((b) => b.id === v.id) && Math.hypot(v.x_m - where.x_m, v.y_m - where.y_m) < 0.05,
        ).length,
      { message: `the station never listed a victim added at (${where.x_m}, ${where.y_m})` },
    )
    .toBe(1);
  const added = (await sheetVictims(request, sid)).find((v) => !before.some((b) => b.id === v.id))!;
  expect(added).toMatchObject({ status: 'confirmed', notes: 'Added by hand at the station.' });
  await expect(page.getByRole('button', { name: new RegExp(`^Victim ${added.id}, confirmed`) })).toBeVisible();
});

test('the sessions page creates a session and imports a session bundle', async ({ page }, testInfo) => {
  test.setTimeout(180_000);
  await page.goto('/');
  await page.getByRole('textbox', { name: 'Name' }).fill('e2e created');
  await page.getByRole('button', { name: 'Create' }).click();
  await expect(page).toHaveURL(/#\/sessions\/\d+$/);
  await expect(page.getByRole('heading', { level: 1 })).toHaveText('e2e created');
  await expect(connection(page)).toHaveText('Live', { timeout: 60_000 });
  await expect(page.getByText('Nothing heard yet.')).toBeVisible();

  // The spec's example bundle (its source is at x = 5.2 m, y = 3.9 m), as a .tar.gz upload.
  const here = path.dirname(fileURLToPath(import.meta.url));
  const bundle = path.resolve(here, '../../../tests/fixtures/example-bundle');
  const archive = testInfo.outputPath('example-bundle.tar.gz');
  execFileSync('tar', ['-czf', archive, '-C', bundle, '.']);
  await page.getByRole('button', { name: 'Sessions' }).click();
  await page.getByLabel('Import a session bundle (.zip or .tar.gz)').setInputFiles(archive);
  await expect(page).not.toHaveURL(/#\/$/, { timeout: 120_000 });
  await expect(connection(page)).toHaveText('Live', { timeout: 60_000 });
  await expect
    .poll(async () => (await listedVictims(page)).length, {
      message: 'the imported bundle did not give exactly one candidate',
      timeout: 60_000,
    })
    .toBe(1);
  const [only] = await listedVictims(page);
  expect(Math.hypot(only!.x_m - 5.2, only!.y_m - 3.9)).toBeLessThan(0.3);
  await screenshot(page, testInfo, 'imported-example-bundle');

  // The same bundle with microphone 1 wired inverted: imported, and said so before it opens.
  const inverted = testInfo.outputPath('inverted-bundle');
  cpSync(bundle, inverted, { recursive: true });
  for (const name of readdirSync(inverted).filter((file) => file.endsWith('.wav'))) {
    writeFileSync(path.join(inverted, name), withChannelNegated(readFileSync(path.join(inverted, name)), 1));
  }
  const invertedArchive = testInfo.outputPath('inverted-bundle.tar.gz');
  execFileSync('tar', ['-czf', invertedArchive, '-C', inverted, '.']);
  await page.getByRole('button', { name: 'Sessions' }).click();
  await page.getByLabel('Import a session bundle (.zip or .tar.gz)').setInputFiles(invertedArchive);
  const warning = page.getByRole('alert').filter({ hasText: 'its recordings look miswired' });
  await expect(warning).toBeVisible({ timeout: 120_000 });
  await expect(warning.getByRole('listitem')).toHaveText([/^r1: .*inverted polarity/]);
  await expect(page).toHaveURL(/#\/$/);
  await screenshot(page, testInfo, 'imported-inverted-bundle');
  await warning.getByRole('button', { name: 'Open example' }).click();
  await expect(page).toHaveURL(/#\/sessions\/\d+$/);
  await expect(page.getByRole('heading', { level: 1 })).toHaveText('example');
});

/** A 16-bit PCM stereo WAV with one channel's samples negated (a microphone wired inverted). */
function withChannelNegated(wav: Buffer, channel: number): Buffer {
  const out = Buffer.from(wav);
  let chunk = 12; // after "RIFF", the size and "WAVE"
  while (out.toString('ascii', chunk, chunk + 4) !== 'data') chunk += 8 + out.readUInt32LE(chunk + 4);
  const start = chunk + 8;
  const end = start + out.readUInt32LE(chunk + 4);
  for (let at = start + 2 * channel; at + 1 < end; at += 4) {
    out.writeInt16LE(Math.max(-32768, Math.min(32767, -out.readInt16LE(at))), at);
  }
  return out;
}

test('the robots panel shows each robot with its state, last seen and batches', async ({ page, request, demoSession }) => {
  await openSession(page, demoSession);
  await page.getByRole('tab', { name: 'Robots & exports' }).click();
  const panel = page.getByRole('region', { name: 'Robots' });
  const { robots } = (await (await request.get(`/api/sessions/${demoSession}/robots`)).json()) as {
    robots: { robot: string; batches: number }[];
  };
  expect(robots.length).toBeGreaterThan(0);
  for (const robot of robots) {
    const row = panel.getByRole('listitem').filter({ hasText: robot.robot });
    await expect(row).toContainText(/online|offline/);
    await expect(row).toContainText(/last seen \d+ s ago/);
    await expect(row).toContainText(/\d+ batches/);
  }
});
