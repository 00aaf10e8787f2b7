/**
 * Performance marks of the console's hot paths (applying a frame, drawing the map), as
 * Performance API measures the browser tests read. Each name keeps its latest
 * `MEASURES_KEPT` entries, so a long mission does not grow the browser's timeline.
 */

export const MEASURES_KEPT = 5000;

const counts = new Map<string, number>();

/** Record `name` as lasting from `started` (a `performance.now()`) until now. */
export function measure(name: string, started: number): void {
  performance.measure(name, { start: started, end: performance.now() });
  const count = (counts.get(name) ?? 0) + 1;
  if (count >= 2 * MEASURES_KEPT) {
    const kept = performance.getEntriesByName(name, 'measure').slice(-MEASURES_KEPT);
    performance.clearMeasures(name);
    for (const entry of kept) performance.measure(name, { start: entry.startTime, end: entry.startTime + entry.duration });
    counts.set(name, kept.length);
  } else {
    counts.set(name, count);
  }
}
