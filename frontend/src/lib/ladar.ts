/**
 * The LADAR map as ROS map_server stores it (a PGM image and its YAML), turned into the
 * console's three classes (occupied, free, unknown) with the YAML's thresholds.
 */

export interface GreyImage {
  width: number;
  height: number;
  maxValue: number;
  /** Grey levels, row 0 at the top, as in the file. */
  pixels: Uint8Array | Uint16Array;
}

/** The YAML keys of a ROS map that decide a pixel's class. */
export interface MapThresholds {
  negate: boolean;
  occupiedThresh: number;
  freeThresh: number;
}

/** The PGM (P5 binary or P2 text) image; throws an Error naming what is wrong. */
export function parsePgm(bytes: Uint8Array): GreyImage {
  let at = 0;
  const token = (): string => {
    for (;;) {
      while (at < bytes.length && /\s/.test(String.fromCharCode(bytes[at]!))) at += 1;
      if (bytes[at] === 0x23) {
        while (at < bytes.length && bytes[at] !== 0x0a) at += 1;
        continue;
      }
      break;
    }
    const start = at;
    while (at < bytes.length && !/\s/.test(String.fromCharCode(bytes[at]!))) at += 1;
    if (start === at) throw new Error('PGM: the header ends early');
    return String.fromCharCode(...bytes.subarray(start, at));
  };
  const magic = token();
  if (magic !== 'P5' && magic !== 'P2') throw new Error(`PGM: magic ${JSON.stringify(magic)} is not P5 or P2`);
  const width = Number(token());
  const height = Number(token());
  const maxValue = Number(token());
  if (![width, height].every((n) => Number.isInteger(n) && n > 0)) throw new Error('PGM: bad width or height');
  if (!Number.isInteger(maxValue) || maxValue < 1 || maxValue > 65535) throw new Error('PGM: bad maximum grey value');
  const count = width * height;
  if (magic === 'P2') {
    const pixels = maxValue < 256 ? new Uint8Array(count) : new Uint16Array(count);
    for (let i = 0; i < count; i += 1) pixels[i] = Number(token());
    return { width, height, maxValue, pixels };
  }
  at += 1; // the single whitespace after the header
  const wide = maxValue >= 256;
  const need = count * (wide ? 2 : 1);
  if (bytes.length - at < need) throw new Error(`PGM: ${bytes.length - at} bytes of pixels, ${need} expected`);
  if (!wide) return { width, height, maxValue, pixels: bytes.slice(at, at + count) };
  const pixels = new Uint16Array(count);
  for (let i = 0; i < count; i += 1) pixels[i] = (bytes[at + 2 * i]! << 8) | bytes[at + 2 * i + 1]!;
  return { width, height, maxValue, pixels };
}

/** The thresholds of a ROS map YAML (map_server's defaults where a key is missing). */
export function mapThresholds(yaml: string): MapThresholds {
  const value = (key: string): string | null => {
    const match = new RegExp(`^\\s*${key}\\s*:\\s*([^#\\n]+)`, 'm').exec(yaml);
    return match ? match[1]!.trim() : null;
  };
  const number = (key: string, fallback: number) => {
    const parsed = Number(value(key));
    return value(key) !== null && Number.isFinite(parsed) ? parsed : fallback;
  };
  const negate = value('negate');
  return {
    negate: negate === '1' || negate === 'true',
    occupiedThresh: number('occupied_thresh', 0.65),
    freeThresh: number('free_thresh', 0.196),
  };
}

export const OCCUPIED_RGBA = [205, 214, 224, 255] as const;
export const FREE_RGBA = [30, 40, 52, 255] as const;
export const UNKNOWN_RGBA = [16, 21, 28, 255] as const;

/** The map's pixels in the console's colours: occupied light, free dark, unknown darker. */
export function occupancyPixels(image: GreyImage, thresholds: MapThresholds): Uint8ClampedArray<ArrayBuffer> {
  const out = new Uint8ClampedArray(new ArrayBuffer(image.width * image.height * 4));
  for (let i = 0; i < image.pixels.length; i += 1) {
    const grey = image.pixels[i]! / image.maxValue;
    const occupancy = thresholds.negate ? grey : 1 - grey;
    const colour =
      occupancy > thresholds.occupiedThresh ? OCCUPIED_RGBA : occupancy < thresholds.freeThresh ? FREE_RGBA : UNKNOWN_RGBA;
    out.set(colour, i * 4);
  }
  return out;
}
