/**
 * The grid's layers as RGBA pixel buffers, one pixel a cell, repainted rectangle by
 * rectangle as frames arrive. Pixel rows run top-down (north up), so that pixel row 0 is
 * the grid's highest row, the way images and the LADAR map are stored.
 */
import {
  CANDIDATE_RGBA,
  type ColourTable,
  heatTable,
  touchColour,
  TRIANGULATED_RGBA,
  valueIndex,
} from './colour';
import { FLAG_CANDIDATE, FLAG_TRIANGULATED } from './frames';
import type { CellRect, SoundGrid } from './grid';

/** Touch counts at which the touch layer's colour saturates. */
export const TOUCH_SATURATION = 12;

/** The pixel rectangle a cell rectangle covers (top-down rows). */
export interface PixelRect {
  x: number;
  y: number;
  width: number;
  height: number;
}

/** The RGBA buffers of one grid: the sound heatmap, the touch counts, the triangulation flags. */
export class LayerPixels {
  readonly width: number;
  readonly height: number;
  readonly heat: Uint8ClampedArray<ArrayBuffer>;
  readonly touches: Uint8ClampedArray<ArrayBuffer>;
  readonly triangulation: Uint8ClampedArray<ArrayBuffer>;
  private readonly table: ColourTable;
  private readonly touchTable: Uint8ClampedArray;

  constructor(private readonly grid: SoundGrid) {
    this.width = grid.geometry.width;
    this.height = grid.geometry.height;
    const bytes = this.width * this.height * 4;
    this.heat = new Uint8ClampedArray(new ArrayBuffer(bytes));
    this.touches = new Uint8ClampedArray(new ArrayBuffer(bytes));
    this.triangulation = new Uint8ClampedArray(new ArrayBuffer(bytes));
    this.table = heatTable(grid.valueBounds[0], grid.valueBounds[1]);
    this.touchTable = new Uint8ClampedArray(4 * (TOUCH_SATURATION + 1));
    for (let t = 0; t <= TOUCH_SATURATION; t += 1) {
      this.touchTable.set(touchColour(t, TOUCH_SATURATION), t * 4);
    }
  }

  /** Repaint the cells of `rect` in every buffer; returns the pixels that changed. */
  paint(rect: CellRect): PixelRect {
    const { value, touches, flags } = this.grid.layers;
    const [low, high] = this.grid.valueBounds;
    const { width, height, table, touchTable } = this;
    for (let r = rect.row0; r < rect.row0 + rect.rows; r += 1) {
      const cellRow = r * width;
      const pixelRow = (height - 1 - r) * width;
      for (let c = rect.col0; c < rect.col0 + rect.cols; c += 1) {
        const cell = cellRow + c;
        const p = (pixelRow + c) * 4;
        const h = valueIndex(value[cell]!, low, high) * 4;
        this.heat[p] = table[h]!;
        this.heat[p + 1] = table[h + 1]!;
        this.heat[p + 2] = table[h + 2]!;
        this.heat[p + 3] = table[h + 3]!;
        const t = Math.min(TOUCH_SATURATION, touches[cell]!) * 4;
        this.touches[p] = touchTable[t]!;
        this.touches[p + 1] = touchTable[t + 1]!;
        this.touches[p + 2] = touchTable[t + 2]!;
        this.touches[p + 3] = touchTable[t + 3]!;
        const f = flags[cell]!;
        const wash =
          (f & FLAG_CANDIDATE) !== 0 ? CANDIDATE_RGBA : (f & FLAG_TRIANGULATED) !== 0 ? TRIANGULATED_RGBA : null;
        if (wash === null) {
          this.triangulation[p + 3] = 0;
        } else {
          this.triangulation.set(wash, p);
        }
      }
    }
    return { x: rect.col0, y: height - rect.row0 - rect.rows, width: rect.cols, height: rect.rows };
  }

  /** The number of heat pixels that are not transparent (what the tests look for). */
  visibleHeatPixels(): number {
    let count = 0;
    for (let p = 3; p < this.heat.length; p += 4) if (this.heat[p]! > 0) count += 1;
    return count;
  }
}
