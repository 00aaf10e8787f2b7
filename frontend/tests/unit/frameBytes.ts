/** Test helper: encode a version-1 grid frame (frames.md), every plane present. */
export function encodeFrame(
  kind: 'snapshot' | 'delta',
  seq: number,
  row0: number,
  col0: number,
  rows: number,
  cols: number,
  value: (i: number) => number,
  touches: (i: number) => number = () => 0,
): ArrayBuffer {
  const cells = rows * cols;
  const buffer = new ArrayBuffer(28 + cells * (4 + 2 + 2 + 2 + 1));
  const view = new DataView(buffer);
  'ESGF'.split('').forEach((c, i) => view.setUint8(i, c.charCodeAt(0)));
  view.setUint8(4, 1);
  view.setUint8(5, kind === 'snapshot' ? 1 : 2);
  view.setUint16(6, 0x1f, true);
  [seq, row0, col0, rows, cols].forEach((n, i) => view.setUint32(8 + 4 * i, n, true));
  let at = 28;
  for (let i = 0; i < cells; i += 1, at += 4) view.setFloat32(at, value(i), true);
  for (let i = 0; i < cells; i += 1, at += 2) view.setUint16(at, touches(i), true);
  for (let i = 0; i < cells; i += 1, at += 2) view.setUint16(at, 0, true);
  for (let i = 0; i < cells; i += 1, at += 2) view.setInt16(at, -1, true);
  return buffer;
}
