/**
 * Colour scales of the map's layers, as 256-entry RGBA lookup tables.
 *
 * The sound heatmap is diverging: negative evidence (a source is not there) in blue,
 * positive evidence in yellow to red, both fading to transparent at 0, so that the LADAR
 * map stays readable where nothing was heard. Touch counts use one sequential scale.
 */

export type Rgba = readonly [number, number, number, number];
export type ColourTable = Uint8ClampedArray;

const NEGATIVE: Rgba[] = [
  [40, 90, 200, 12],
  [60, 110, 220, 80],
];
const POSITIVE: Rgba[] = [
  [255, 235, 110, 110],
  [255, 190, 40, 190],
  [245, 100, 25, 215],
  [220, 20, 30, 240],
];

function mix(stops: readonly Rgba[], t: number): Rgba {
  const clamped = Math.min(1, Math.max(0, t));
  const at = clamped * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(at));
  const f = at - i;
  const a = stops[i] as Rgba;
  const b = stops[i + 1] as Rgba;
  return [0, 1, 2, 3].map((k) => Math.round(a[k]! + (b[k]! - a[k]!) * f)) as unknown as Rgba;
}

/** The index of `value` in a 256-entry table spanning [low, high], 0 sitting at its own entry. */
export function valueIndex(value: number, low: number, high: number): number {
  if (!(value === value)) return zeroIndex(low, high);
  const span = high - low;
  if (span <= 0) return 0;
  const i = Math.round(((value - low) / span) * 255);
  return i < 0 ? 0 : i > 255 ? 255 : i;
}

function zeroIndex(low: number, high: number): number {
  return valueIndex(Math.min(high, Math.max(low, 0)), low, high);
}

/** The heatmap table for values within [low, high]: blue below 0, yellow to red above. */
export function heatTable(low: number, high: number): ColourTable {
  const table = new Uint8ClampedArray(256 * 4);
  for (let i = 0; i < 256; i += 1) {
    const value = low + ((high - low) * i) / 255;
    const colour =
      value < 0 && low < 0
        ? mix(NEGATIVE, value / low)
        : value > 0 && high > 0
          ? mix(POSITIVE, value / high)
          : ([0, 0, 0, 0] as const);
    table.set(colour, i * 4);
  }
  table.set([0, 0, 0, 0], zeroIndex(low, high) * 4);
  return table;
}

/** The heat scale from `low` to `high` as a CSS linear gradient of `steps` + 1 stops (the legend). */
export function heatGradient(low: number, high: number, steps = 20): string {
  const table = heatTable(low, high);
  const stops = Array.from({ length: steps + 1 }, (_, k) => {
    const i = valueIndex(low + ((high - low) * k) / steps, low, high) * 4;
    const alpha = (table[i + 3]! / 255).toFixed(3);
    return `rgba(${table[i]}, ${table[i + 1]}, ${table[i + 2]}, ${alpha}) ${(k / steps) * 100}%`;
  });
  return `linear-gradient(to right, ${stops.join(', ')})`;
}

/** The touch-count table: 0 transparent, then light to deep violet up to `saturateAt` poses. */
export function touchColour(touches: number, saturateAt: number): Rgba {
  if (touches <= 0) return [0, 0, 0, 0];
  const t = Math.min(1, touches / Math.max(1, saturateAt));
  return mix(
    [
      [200, 180, 255, 60],
      [140, 90, 230, 150],
      [90, 30, 180, 210],
    ],
    t,
  );
}

/** Cells with the true-triangulation flag: a cyan wash. */
export const TRIANGULATED_RGBA: Rgba = [40, 220, 220, 110];
/** Cells passing every candidate filter: a brighter cyan. */
export const CANDIDATE_RGBA: Rgba = [120, 255, 200, 170];
