import { describe, expect, it } from 'vitest';
import { heatTable, valueIndex } from '../../src/lib/colour';
import { FLAG_TRIANGULATED } from '../../src/lib/frames';
import { SoundGrid } from '../../src/lib/grid';
import { LayerPixels } from '../../src/lib/paint';

describe('the heat scale', () => {
  it('is transparent at 0, blue below and warm above, more opaque further from 0', () => {
    const table = heatTable(-2, 3);
    const rgba = (v: number) => Array.from(table.subarray(valueIndex(v, -2, 3) * 4, valueIndex(v, -2, 3) * 4 + 4));
    expect(rgba(0)[3]).toBe(0);
    const [r1, , b1, a1] = rgba(-2);
    expect(b1!).toBeGreaterThan(r1!);
    const [r2, , b2, a2] = rgba(3);
    expect(r2!).toBeGreaterThan(b2!);
    expect(a2!).toBeGreaterThan(rgba(0.5)[3]!);
    expect(a1!).toBeGreaterThan(rgba(-0.5)[3]!);
  });

  it('clamps values outside the bounds and treats NaN as 0', () => {
    expect(valueIndex(99, -2, 3)).toBe(255);
    expect(valueIndex(-99, -2, 3)).toBe(0);
    expect(valueIndex(Number.NaN, -2, 3)).toBe(valueIndex(0, -2, 3));
  });
});

describe('LayerPixels', () => {
  it('paints a cell rectangle north up: grid row 0 is the bottom pixel row', () => {
    const grid = new SoundGrid({ origin_x_m: 0, origin_y_m: 0, cell_m: 1, width: 3, height: 2 }, [-2, 3], 0, 0);
    grid.layers.value[0] = 3; // row 0, col 0: bottom-left
    grid.layers.touches[0] = 4;
    grid.layers.flags[5] = FLAG_TRIANGULATED; // row 1, col 2: top-right
    const pixels = new LayerPixels(grid);
    const changed = pixels.paint({ row0: 0, col0: 0, rows: 2, cols: 3 });
    expect(changed).toEqual({ x: 0, y: 0, width: 3, height: 2 });
    const bottomLeft = (1 * 3 + 0) * 4;
    expect(pixels.heat[bottomLeft + 3]).toBeGreaterThan(0);
    expect(pixels.heat[3]).toBe(0); // top-left pixel: value 0
    expect(pixels.touches[bottomLeft + 3]).toBeGreaterThan(0);
    expect(pixels.triangulation[(0 * 3 + 2) * 4 + 3]).toBeGreaterThan(0);
    expect(pixels.visibleHeatPixels()).toBe(1);
  });

  it('reports the pixel rectangle of a delta in the top-down image', () => {
    const grid = new SoundGrid({ origin_x_m: 0, origin_y_m: 0, cell_m: 1, width: 5, height: 4 }, [-1, 1], 0, 0);
    const pixels = new LayerPixels(grid);
    expect(pixels.paint({ row0: 1, col0: 2, rows: 2, cols: 3 })).toEqual({ x: 2, y: 1, width: 3, height: 2 });
  });
});
