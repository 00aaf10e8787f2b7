/**
 * The station's binary grid frames, version 1 (shared-schema/frames.md).
 *
 * A 28-byte little-endian header, then one plane per bit of the layer mask, widest cell
 * type first, each `rows × cols` cells row by row. The header is 28 bytes and planes come
 * widest first, so every plane starts aligned and is viewed in place, not copied.
 */

export const FRAME_MAGIC = 'ESGF';
export const FRAME_VERSION = 1;
export const FRAME_HEADER_BYTES = 28;

export type FrameKind = 'snapshot' | 'delta';

/** The planes of a frame, in mask-bit order. */
export const LAYERS = ['value', 'touches', 'hits', 'sector_id', 'flags'] as const;
export type LayerName = (typeof LAYERS)[number];

/** Flag bits of the `flags` plane. */
export const FLAG_TRIANGULATED = 1;
export const FLAG_CANDIDATE = 2;

export interface LayerArrays {
  value: Float32Array;
  touches: Uint16Array;
  hits: Uint16Array;
  sector_id: Int16Array;
  flags: Uint8Array;
}

export interface GridFrame {
  kind: FrameKind;
  seq: number;
  row0: number;
  col0: number;
  rows: number;
  cols: number;
  /** The planes the frame carries (the station sends all five). */
  layers: Partial<LayerArrays>;
}

/** A frame the decoder refuses, saying which field is wrong. */
export class FrameError extends Error {
  override name = 'FrameError';
}

type PlaneType =
  | Float32ArrayConstructor
  | Uint16ArrayConstructor
  | Int16ArrayConstructor
  | Uint8ArrayConstructor;

const PLANE_TYPES: Record<LayerName, PlaneType> = {
  value: Float32Array,
  touches: Uint16Array,
  hits: Uint16Array,
  sector_id: Int16Array,
  flags: Uint8Array,
};

const KINDS: Record<number, FrameKind> = { 1: 'snapshot', 2: 'delta' };
const KNOWN_MASK = (1 << LAYERS.length) - 1;

/** Decode one binary frame; throws a `FrameError` naming what is wrong. */
export function decodeFrame(buffer: ArrayBuffer): GridFrame {
  if (buffer.byteLength < FRAME_HEADER_BYTES) {
    throw new FrameError(
      `frame of ${buffer.byteLength} bytes is shorter than its ${FRAME_HEADER_BYTES}-byte header`,
    );
  }
  const view = new DataView(buffer);
  const magic = String.fromCharCode(...new Uint8Array(buffer, 0, 4));
  if (magic !== FRAME_MAGIC) throw new FrameError(`bad magic ${JSON.stringify(magic)}`);
  const version = view.getUint8(4);
  if (version !== FRAME_VERSION) throw new FrameError(`unsupported frame version ${version}`);
  const kindCode = view.getUint8(5);
  const kind = KINDS[kindCode];
  if (kind === undefined) throw new FrameError(`unknown frame kind ${kindCode}`);
  const mask = view.getUint16(6, true);
  if ((mask & ~KNOWN_MASK) !== 0) {
    throw new FrameError(`layer mask 0x${mask.toString(16)} sets bits 5–15, unknown in version 1`);
  }
  const seq = view.getUint32(8, true);
  const row0 = view.getUint32(12, true);
  const col0 = view.getUint32(16, true);
  const rows = view.getUint32(20, true);
  const cols = view.getUint32(24, true);
  const cells = rows * cols;
  const present = LAYERS.filter((_, bit) => (mask & (1 << bit)) !== 0);
  const expected =
    FRAME_HEADER_BYTES +
    present.reduce((sum, name) => sum + cells * PLANE_TYPES[name].BYTES_PER_ELEMENT, 0);
  if (buffer.byteLength !== expected) {
    throw new FrameError(
      `frame of ${buffer.byteLength} bytes, but its header (${rows}×${cols}, mask 0x${mask.toString(16)}) needs ${expected}`,
    );
  }
  const layers: Partial<LayerArrays> = {};
  let offset = FRAME_HEADER_BYTES;
  for (const name of present) {
    const Plane = PLANE_TYPES[name];
    (layers as Record<LayerName, unknown>)[name] = new Plane(buffer, offset, cells);
    offset += cells * Plane.BYTES_PER_ELEMENT;
  }
  return { kind, seq, row0, col0, rows, cols, layers };
}
