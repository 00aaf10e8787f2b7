/**
 * The console's copy of the session's grid layers, kept up to date by binary frames.
 *
 * A snapshot (its JSON announcement, then its row bands) replaces everything; each delta
 * must carry the sequence number one above the frame before it, or the grid asks for a
 * resync. Every applied frame is reported as a changed rectangle, so that the map redraws
 * only those cells.
 */
import type { GridOut } from './contracts';
import { type GridFrame, type LayerArrays } from './frames';

export type GridGeometry = GridOut;

/** Cells changed by one frame: rows `row0 … row0+rows-1`, columns `col0 … col0+cols-1`. */
export interface CellRect {
  row0: number;
  col0: number;
  rows: number;
  cols: number;
}

/** What became of a frame offered to the grid. */
export type FrameOutcome =
  | { kind: 'applied'; rect: CellRect; complete: boolean }
  | { kind: 'gap'; expected: number; got: number }
  | { kind: 'ignored'; reason: string };

function emptyLayers(cells: number): LayerArrays {
  return {
    value: new Float32Array(cells),
    touches: new Uint16Array(cells),
    hits: new Uint16Array(cells),
    sector_id: new Int16Array(cells).fill(-1),
    flags: new Uint8Array(cells),
  };
}

/** The grid of one snapshot and the deltas after it. */
export class SoundGrid {
  readonly geometry: GridGeometry;
  readonly valueBounds: readonly [number, number];
  readonly layers: LayerArrays;
  /** Sequence number of the last frame applied. */
  seq: number;
  private bandsMissing: number;

  /** An empty grid waiting for the `frames` row bands of the snapshot numbered `seq`. */
  constructor(geometry: GridGeometry, valueBounds: readonly [number, number], seq: number, frames: number) {
    this.geometry = geometry;
    this.valueBounds = valueBounds;
    this.layers = emptyLayers(geometry.width * geometry.height);
    this.seq = seq;
    this.bandsMissing = frames;
  }

  /** True once every band of the snapshot arrived: the grid shows the station's map. */
  get complete(): boolean {
    return this.bandsMissing === 0;
  }

  /** Apply one frame, or say why not (a gap in the sequence needs a resync). */
  apply(frame: GridFrame): FrameOutcome {
    const { width, height } = this.geometry;
    if (frame.row0 + frame.rows > height || frame.col0 + frame.cols > width) {
      return {
        kind: 'ignored',
        reason: `frame ${frame.rows}×${frame.cols} at (${frame.row0}, ${frame.col0}) leaves the ${height}×${width} grid`,
      };
    }
    if (frame.kind === 'snapshot') {
      if (frame.seq !== this.seq || this.bandsMissing === 0) {
        return { kind: 'ignored', reason: `snapshot band of seq ${frame.seq} not announced` };
      }
      this.bandsMissing -= 1;
    } else {
      if (!this.complete) return { kind: 'gap', expected: this.seq, got: frame.seq };
      if (frame.seq <= this.seq) return { kind: 'ignored', reason: `old delta ${frame.seq}` };
      if (frame.seq !== this.seq + 1) return { kind: 'gap', expected: this.seq + 1, got: frame.seq };
      this.seq = frame.seq;
    }
    this.copy(frame);
    const rect = { row0: frame.row0, col0: frame.col0, rows: frame.rows, cols: frame.cols };
    return { kind: 'applied', rect, complete: this.complete };
  }

  /** The cell holding the map point (x, y) in metres, or null outside the grid. */
  cellAt(x_m: number, y_m: number): { row: number; col: number } | null {
    const { origin_x_m, origin_y_m, cell_m, width, height } = this.geometry;
    const col = Math.floor((x_m - origin_x_m) / cell_m);
    const row = Math.floor((y_m - origin_y_m) / cell_m);
    if (row < 0 || col < 0 || row >= height || col >= width) return null;
    return { row, col };
  }

  private copy(frame: GridFrame): void {
    const width = this.geometry.width;
    for (const name of Object.keys(frame.layers) as (keyof LayerArrays)[]) {
      const source = frame.layers[name];
      const target = this.layers[name];
      if (source === undefined) continue;
      for (let r = 0; r < frame.rows; r += 1) {
        const from = r * frame.cols;
        target.set(source.subarray(from, from + frame.cols), (frame.row0 + r) * width + frame.col0);
      }
    }
  }
}
