import { describe, expect, it } from 'vitest';
import { measure, MEASURES_KEPT } from '../../src/lib/timing';

describe('measure', () => {
  it('records a measure of the time since its start', () => {
    const started = performance.now();
    measure('test:one', started);
    const [entry] = performance.getEntriesByName('test:one', 'measure');
    expect(entry?.startTime).toBeCloseTo(started, 3);
    expect(entry?.duration).toBeGreaterThanOrEqual(0);
  });

  it('keeps only the latest entries of a name over a long run', () => {
    for (let i = 0; i < 2 * MEASURES_KEPT + 10; i += 1) measure('test:many', performance.now());
    const kept = performance.getEntriesByName('test:many', 'measure').length;
    expect(kept).toBeLessThanOrEqual(2 * MEASURES_KEPT);
    expect(kept).toBeGreaterThanOrEqual(MEASURES_KEPT);
  });
});
