import { describe, expect, it } from 'vitest';
import { FREE_RGBA, mapThresholds, OCCUPIED_RGBA, occupancyPixels, parsePgm, UNKNOWN_RGBA } from '../../src/lib/ladar';

const encoder = new TextEncoder();
function pgm(header: string, pixels: number[]): Uint8Array {
  const head = encoder.encode(header);
  const out = new Uint8Array(head.length + pixels.length);
  out.set(head);
  out.set(pixels, head.length);
  return out;
}

describe('parsePgm', () => {
  it('reads a binary P5 image with a comment, as map_server writes it', () => {
    const image = parsePgm(pgm('P5\n# CREATOR: map_saver\n3 2\n255\n', [0, 205, 254, 254, 0, 205]));
    expect(image).toMatchObject({ width: 3, height: 2, maxValue: 255 });
    expect(Array.from(image.pixels)).toEqual([0, 205, 254, 254, 0, 205]);
  });

  it('reads a text P2 image', () => {
    const image = parsePgm(encoder.encode('P2 2 1 255 7 9\n'));
    expect(Array.from(image.pixels)).toEqual([7, 9]);
  });

  it('refuses what is not a PGM, and a truncated one, saying so', () => {
    expect(() => parsePgm(encoder.encode('P6 1 1 255 xxx'))).toThrow(/magic "P6"/);
    expect(() => parsePgm(pgm('P5 4 4 255\n', [1, 2, 3]))).toThrow(/3 bytes of pixels, 16 expected/);
    expect(() => parsePgm(encoder.encode('P5 0 4 255\n'))).toThrow(/width or height/);
  });
});

describe('occupancy classes', () => {
  it('uses the YAML thresholds: dark pixels occupied, light free, between unknown', () => {
    const thresholds = mapThresholds('image: map.pgm\nresolution: 0.05\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n');
    expect(thresholds).toEqual({ negate: false, occupiedThresh: 0.65, freeThresh: 0.196 });
    const rgba = occupancyPixels(parsePgm(pgm('P5 3 1 255\n', [0, 254, 205])), thresholds);
    expect(Array.from(rgba.subarray(0, 4))).toEqual([...OCCUPIED_RGBA]);
    expect(Array.from(rgba.subarray(4, 8))).toEqual([...FREE_RGBA]);
    expect(Array.from(rgba.subarray(8, 12))).toEqual([...UNKNOWN_RGBA]);
  });

  it('inverts with negate and falls back to map_server defaults', () => {
    const thresholds = mapThresholds('negate: 1\n');
    expect(thresholds).toEqual({ negate: true, occupiedThresh: 0.65, freeThresh: 0.196 });
    const rgba = occupancyPixels(parsePgm(pgm('P5 1 1 255\n', [0])), thresholds);
    expect(Array.from(rgba.subarray(0, 4))).toEqual([...FREE_RGBA]);
  });
});
