import { describe, expect, it } from 'vitest';
import { fitTo, panBy, scaleBar, toMap, toScreen, zoomAt } from '../../src/lib/view';

const view = { scale: 50, centreX_m: 2, centreY_m: 3, width: 800, height: 600 };

describe('the map view transform', () => {
  it('puts the centre in the middle, y up on the map and down on screen', () => {
    expect(toScreen(view, 2, 3)).toEqual([400, 300]);
    expect(toScreen(view, 3, 4)).toEqual([450, 250]);
    expect(toMap(view, 450, 250)).toEqual([3, 4]);
  });

  it('zooms about the cursor: the point under it stays put', () => {
    const zoomed = zoomAt(view, 2, 100, 500);
    const [x, y] = toMap(view, 100, 500);
    const [sx, sy] = toScreen(zoomed, x, y);
    expect(sx).toBeCloseTo(100);
    expect(sy).toBeCloseTo(500);
    expect(zoomed.scale).toBe(100);
  });

  it('clamps the zoom', () => {
    expect(zoomAt(view, 1e9, 0, 0).scale).toBe(2000);
    expect(zoomAt(view, 1e-9, 0, 0).scale).toBe(2);
  });

  it('pans with the drag: the map follows the pointer', () => {
    const moved = panBy(view, 50, -50);
    expect(toScreen(moved, 2, 3)).toEqual([450, 250]);
  });

  it('fits an extent inside the view with its margin', () => {
    const fitted = fitTo(view, { minX_m: 0, minY_m: 0, maxX_m: 10, maxY_m: 5 }, 0);
    expect(fitted.scale).toBe(80);
    expect(toScreen(fitted, 0, 5)).toEqual([0, 100]);
    expect(toScreen(fitted, 10, 0)).toEqual([800, 500]);
  });

  it('draws a scale bar of a round length no longer than asked', () => {
    expect(scaleBar({ ...view, scale: 50 }, 120)).toEqual({ metres: 2, px: 100, label: '2 m' });
    expect(scaleBar({ ...view, scale: 1000 }, 120)).toEqual({ metres: 0.1, px: 100, label: '10 cm' });
    expect(scaleBar({ ...view, scale: 10 }, 120).label).toBe('10 m');
  });
});
