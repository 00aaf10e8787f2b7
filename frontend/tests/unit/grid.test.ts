import { describe, expect, it } from 'vitest';
import type { GridFrame } from '../../src/lib/frames';
import { SoundGrid } from '../../src/lib/grid';

const geometry = { origin_x_m: -1, origin_y_m: 2, cell_m: 0.5, width: 4, height: 3 };

function frame(kind: GridFrame['kind'], seq: number, row0: number, col0: number, values: number[][]): GridFrame {
  const rows = values.length;
  const cols = values[0]!.length;
  return { kind, seq, row0, col0, rows, cols, layers: { value: Float32Array.from(values.flat()) } };
}

function valueRows(grid: SoundGrid): number[][] {
  const { width, height } = grid.geometry;
  return Array.from({ length: height }, (_, r) => Array.from(grid.layers.value.subarray(r * width, (r + 1) * width)));
}

describe('SoundGrid', () => {
  it('is complete once every announced snapshot band arrived', () => {
    const grid = new SoundGrid(geometry, [-2, 3], 7, 2);
    expect(grid.complete).toBe(false);
    expect(grid.apply(frame('snapshot', 7, 0, 0, [[1, 2, 3, 4], [5, 6, 7, 8]]))).toMatchObject({ kind: 'applied', complete: false });
    expect(grid.apply(frame('snapshot', 7, 2, 0, [[9, 10, 11, 12]]))).toMatchObject({ kind: 'applied', complete: true });
    expect(valueRows(grid)).toEqual([
      [1, 2, 3, 4],
      [5, 6, 7, 8],
      [9, 10, 11, 12],
    ]);
  });

  it('applies a delta into its rectangle only', () => {
    const grid = new SoundGrid(geometry, [-2, 3], 0, 0);
    const outcome = grid.apply(frame('delta', 1, 1, 2, [[-1.5, 2.5]]));
    expect(outcome).toEqual({ kind: 'applied', rect: { row0: 1, col0: 2, rows: 1, cols: 2 }, complete: true });
    expect(valueRows(grid)).toEqual([
      [0, 0, 0, 0],
      [0, 0, -1.5, 2.5],
      [0, 0, 0, 0],
    ]);
    expect(grid.seq).toBe(1);
  });

  it('reports a gap in the sequence and does not apply the frame', () => {
    const grid = new SoundGrid(geometry, [-2, 3], 4, 0);
    expect(grid.apply(frame('delta', 6, 0, 0, [[1]]))).toEqual({ kind: 'gap', expected: 5, got: 6 });
    expect(grid.layers.value[0]).toBe(0);
  });

  it('asks for a resync when a delta comes before the snapshot is complete', () => {
    const grid = new SoundGrid(geometry, [-2, 3], 4, 1);
    expect(grid.apply(frame('delta', 5, 0, 0, [[1]]))).toMatchObject({ kind: 'gap' });
  });

  it('ignores old deltas and unannounced snapshot bands', () => {
    const grid = new SoundGrid(geometry, [-2, 3], 4, 0);
    expect(grid.apply(frame('delta', 3, 0, 0, [[1]]))).toMatchObject({ kind: 'ignored' });
    expect(grid.apply(frame('snapshot', 9, 0, 0, [[1, 1, 1, 1]]))).toMatchObject({ kind: 'ignored' });
    expect(grid.layers.value[0]).toBe(0);
  });

  it('ignores a frame that leaves the grid', () => {
    const grid = new SoundGrid(geometry, [-2, 3], 0, 0);
    const outcome = grid.apply(frame('delta', 1, 2, 3, [[1, 2]]));
    expect(outcome.kind === 'ignored' && outcome.reason).toMatch(/leaves the 3×4 grid/);
  });

  it('finds the cell of a map point, lower-left corner at the origin', () => {
    const grid = new SoundGrid(geometry, [-2, 3], 0, 0);
    expect(grid.cellAt(-1, 2)).toEqual({ row: 0, col: 0 });
    expect(grid.cellAt(0.99, 3.49)).toEqual({ row: 2, col: 3 });
    expect(grid.cellAt(1.0, 2)).toBeNull();
    expect(grid.cellAt(-1.01, 2)).toBeNull();
  });
});
