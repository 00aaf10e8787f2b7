import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { decodeFrame, FRAME_HEADER_BYTES, FrameError, LAYERS } from '../../src/lib/frames';

interface Vector {
  name: string;
  hex: string;
  decoded: {
    kind: string;
    seq: number;
    row0: number;
    col0: number;
    rows: number;
    cols: number;
    layers: Record<string, number[][]>;
  };
}

const vectors = (
  JSON.parse(readFileSync(join(__dirname, '../../../shared-schema/frame-vectors.json'), 'utf8')) as {
    vectors: Vector[];
  }
).vectors;

function bytesOf(hex: string): ArrayBuffer {
  const bytes = new Uint8Array(hex.length / 2);
  for (let i = 0; i < bytes.length; i += 1) bytes[i] = parseInt(hex.slice(2 * i, 2 * i + 2), 16);
  return bytes.buffer;
}

function header(fields: Partial<{ magic: string; version: number; kind: number; mask: number; rows: number; cols: number }>): ArrayBuffer {
  const buffer = new ArrayBuffer(FRAME_HEADER_BYTES);
  const view = new DataView(buffer);
  const magic = fields.magic ?? 'ESGF';
  for (let i = 0; i < 4; i += 1) view.setUint8(i, magic.charCodeAt(i));
  view.setUint8(4, fields.version ?? 1);
  view.setUint8(5, fields.kind ?? 2);
  view.setUint16(6, fields.mask ?? 0x01, true);
  view.setUint32(20, fields.rows ?? 0, true);
  view.setUint32(24, fields.cols ?? 0, true);
  return buffer;
}

describe('decodeFrame on the shared test vectors', () => {
  it('has vectors to decode', () => {
    expect(vectors.length).toBeGreaterThanOrEqual(3);
  });
  for (const vector of vectors) {
    it(`decodes ${vector.name} to its meaning`, () => {
      const frame = decodeFrame(bytesOf(vector.hex));
      const { layers: expectedLayers, ...expectedHeader } = vector.decoded;
      expect({ kind: frame.kind, seq: frame.seq, row0: frame.row0, col0: frame.col0, rows: frame.rows, cols: frame.cols }).toEqual(
        expectedHeader,
      );
      expect(Object.keys(frame.layers).sort()).toEqual(Object.keys(expectedLayers).sort());
      for (const name of LAYERS) {
        const plane = frame.layers[name];
        const expected = expectedLayers[name];
        if (expected === undefined) continue;
        expect(plane).toBeDefined();
        const rows = Array.from({ length: frame.rows }, (_, r) =>
          Array.from(plane!.subarray(r * frame.cols, (r + 1) * frame.cols)),
        );
        expect(rows).toEqual(expected);
      }
    });
  }
});

describe('decodeFrame refuses what is not a version-1 frame', () => {
  it('refuses a frame shorter than its header', () => {
    expect(() => decodeFrame(new ArrayBuffer(10))).toThrow(/shorter than its 28-byte header/);
  });
  it('refuses another magic', () => {
    expect(() => decodeFrame(header({ magic: 'XSGF' }))).toThrow(/bad magic "XSGF"/);
  });
  it('refuses another version', () => {
    expect(() => decodeFrame(header({ version: 2 }))).toThrow(/unsupported frame version 2/);
  });
  it('refuses an unknown kind', () => {
    expect(() => decodeFrame(header({ kind: 7 }))).toThrow(/unknown frame kind 7/);
  });
  it('refuses mask bits beyond the five planes', () => {
    expect(() => decodeFrame(header({ mask: 0x21 }))).toThrow(/mask 0x21/);
  });
  it('refuses a length that does not match the header', () => {
    const buffer = header({ rows: 2, cols: 2, mask: 0x01 });
    expect(() => decodeFrame(buffer)).toThrow(FrameError);
    expect(() => decodeFrame(buffer)).toThrow(/needs 44/);
  });
  it('follows the mask: only the planes it names, in bit order', () => {
    // touches (uint16) then flags (uint8), 1×3 cells.
    const buffer = new ArrayBuffer(FRAME_HEADER_BYTES + 3 * 2 + 3);
    const view = new DataView(buffer);
    new Uint8Array(buffer).set(new Uint8Array(header({ mask: 0b10010, rows: 1, cols: 3 })));
    [5, 6, 7].forEach((t, i) => view.setUint16(FRAME_HEADER_BYTES + 2 * i, t, true));
    [1, 0, 3].forEach((f, i) => view.setUint8(FRAME_HEADER_BYTES + 6 + i, f));
    const frame = decodeFrame(buffer);
    expect(Array.from(frame.layers.touches!)).toEqual([5, 6, 7]);
    expect(Array.from(frame.layers.flags!)).toEqual([1, 0, 3]);
    expect(frame.layers.value).toBeUndefined();
  });
});
