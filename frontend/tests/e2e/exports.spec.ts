/**
 * Every export button of the demo session downloads a file that parses as its format.
 */
import { readFileSync } from 'node:fs';
import { expect, openSession, test, type Victim, victimsOf } from './support/fixtures';

/** The file names of a zip archive's central directory (no decompression needed). */
function zipNames(bytes: Buffer): string[] {
  const end = bytes.lastIndexOf(Buffer.from([0x50, 0x4b, 0x05, 0x06]));
  if (end < 0) throw new Error('no end-of-central-directory record');
  const entries = bytes.readUInt16LE(end + 10);
  let at = bytes.readUInt32LE(end + 16);
  const names: string[] = [];
  for (let i = 0; i < entries; i += 1) {
    if (bytes.readUInt32LE(at) !== 0x02014b50) throw new Error(`central directory entry ${i} has a bad signature`);
    const nameLength = bytes.readUInt16LE(at + 28);
    const extraLength = bytes.readUInt16LE(at + 30);
    const commentLength = bytes.readUInt16LE(at + 32);
    names.push(bytes.subarray(at + 46, at + 46 + nameLength).toString('utf8'));
    at += 46 + nameLength + extraLength + commentLength;
  }
  return names;
}

/** The cells of one CSV line (RFC 4180 quoting; the pois sheet has no line breaks in cells here). */
function csvCells(line: string): string[] {
  const cells: string[] = [];
  let cell = '';
  let quoted = false;
  for (let i = 0; i < line.length; i += 1) {
    const c = line[i]!;
    if (quoted) {
      if (c === '"' && line[i + 1] === '"') {
        cell += '"';
        i += 1;
      } else if (c === '"') quoted = false;
      else cell += c;
    } else if (c === '"') quoted = true;
    else if (c === ',') {
      cells.push(cell);
      cell = '';
    } else cell += c;
  }
  cells.push(cell);
  return cells;
}

test('each export downloads and parses', async ({ page, request, demoSession }, testInfo) => {
  const sid = demoSession;
  await expect
    .poll(async () => (await victimsOf(request, sid)).length, { message: 'the demo session has no victims to export', timeout: 90_000 })
    .toBeGreaterThan(0);
  await openSession(page, sid);
  await page.getByRole('tab', { name: 'Robots & exports' }).click();
  await expect(page.getByRole('heading', { name: 'Exports' })).toBeVisible();

  // Each check gets the victims as the station lists them just after the download.
  const checks: Record<string, { file: string; check: (bytes: Buffer, victims: Victim[]) => void }> = {
    'Victims (JSON)': {
      file: 'victims.json',
      check: (bytes, victims) => {
        const doc = JSON.parse(bytes.toString('utf8')) as { format: string; victims: { id: number }[] };
        expect(doc.format).toBe('earshot-victims/1');
        expect(doc.victims.map((v) => v.id).sort()).toEqual(victims.map((v) => v.id).sort());
      },
    },
    'RoboCup pois (CSV)': {
      file: 'pois.csv',
      check: (bytes, victims) => {
        const lines = bytes.toString('utf8').split(/\r?\n/);
        expect(csvCells(lines[0]!)).toEqual(['pois']);
        expect(csvCells(lines[1]!)).toEqual(['1.2']);
        const header = lines.indexOf('id,time,text,x,y,z,robot,mode,type');
        expect(header, 'no pois table header').toBeGreaterThan(1);
        expect(lines[header - 1], 'no blank line before the table').toBe('');
        const rows = lines.slice(header + 1).filter((l) => l !== '').map(csvCells);
        expect(rows.length).toBe(victims.filter((v) => v.status !== 'rejected').length);
        for (const row of rows) {
          expect(row).toHaveLength(9);
          expect(Number.isFinite(Number(row[3])) && Number.isFinite(Number(row[4])), `bad x, y in ${row.join(',')}`).toBe(true);
        }
      },
    },
    'Victim sheet (PDF)': {
      file: 'sheet.pdf',
      check: (bytes) => {
        expect(bytes.subarray(0, 5).toString('latin1')).toBe('%PDF-');
        expect(bytes.subarray(-1024).toString('latin1')).toContain('%%EOF');
      },
    },
    'Map image (TIFF)': {
      file: 'map.tif',
      check: (bytes) => {
        const magic = bytes.subarray(0, 4).toString('latin1');
        expect(['II*\0', 'MM\0*']).toContain(magic);
        expect(bytes.length).toBeGreaterThan(1000);
      },
    },
    'Map world file (TFW)': {
      file: 'map.tfw',
      check: (bytes) => {
        const lines = bytes.toString('utf8').trim().split(/\r?\n/);
        expect(lines).toHaveLength(6);
        const numbers = lines.map((l) => Number(l.trim()));
        for (const [i, n] of numbers.entries()) expect(Number.isFinite(n), `TFW line ${i + 1}: ${lines[i]}`).toBe(true);
        expect(numbers[0], 'pixel width').toBeGreaterThan(0);
        expect(numbers[3], 'pixel height (negative: north up)').toBeLessThan(0);
      },
    },
    'Session bundle (ZIP)': {
      file: 'bundle.zip',
      check: (bytes) => {
        expect(bytes.subarray(0, 4).equals(Buffer.from([0x50, 0x4b, 0x03, 0x04]))).toBe(true);
        expect(zipNames(bytes)).toContain('session.json');
      },
    },
  };

  const exportButtons = page.getByRole('region', { name: 'Exports' }).getByRole('button');
  await expect(exportButtons).toHaveText(Object.keys(checks));
  for (const [label, { file, check }] of Object.entries(checks)) {
    const [download] = await Promise.all([
      page.waitForEvent('download', { timeout: 30_000 }),
      page.getByRole('button', { name: label }).click(),
    ]);
    expect(download.suggestedFilename()).toBe(`session-${sid}-${file}`);
    const saved = testInfo.outputPath(download.suggestedFilename());
    await download.saveAs(saved);
    const bytes = readFileSync(saved);
    const victims = await victimsOf(request, sid);
    expect(bytes.length, `${file} is empty`).toBeGreaterThan(0);
    await test.step(`${label} parses`, () => check(bytes, victims));
    await expect(page.getByRole('button', { name: label })).toBeEnabled();
  }
  await expect(page.getByRole('alert')).toHaveCount(0);
});
