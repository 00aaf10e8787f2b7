import { describe, expect, it } from 'vitest';
import type { Victim } from '../../src/lib/api';
import type { StationMessage } from '../../src/lib/contracts';
import type { QueuedDecision } from '../../src/lib/outbox';
import { ConsoleStore, shownVictims } from '../../src/lib/store';
import { encodeFrame } from './frameBytes';

const grid = { origin_x_m: 0, origin_y_m: 0, cell_m: 0.1, width: 4, height: 4 };

function victim(id: number, confidence: number, status: Victim['status'] = 'candidate'): Victim {
  return {
    id,
    status,
    x_m: id,
    y_m: 1,
    confidence,
    covariance_m2: [
      [0.01, 0],
      [0, 0.01],
    ],
    area_m2: 0.1,
    observations: 3,
    robots: ['r1'],
    first_heard_s: 1,
    last_heard_s: 9,
    signs_of_life: { sound: true, visual: null, heat: null, co2: null, motion: null },
    notes: '',
  };
}

function snapshot(seq: number, frames: number, victims: Victim[] = []): StationMessage {
  return { type: 'snapshot', seq, frames, grid, parameters: { touch_min: 2 }, value_bounds: [-2, 3], victims };
}

describe('ConsoleStore', () => {
  it('holds the snapshot, then applies deltas in sequence', () => {
    const store = new ConsoleStore();
    const rects: unknown[] = [];
    store.onCells((rect) => rects.push(rect));
    store.receive(snapshot(10, 1, [victim(1, 0.5)]));
    expect(store.getState().grid?.complete).toBe(false);
    expect(store.receiveFrame(encodeFrame('snapshot', 10, 0, 0, 4, 4, () => 1))).toBe('ok');
    expect(store.getState().grid?.complete).toBe(true);
    expect(store.receiveFrame(encodeFrame('delta', 11, 1, 1, 1, 2, () => 2.5))).toBe('ok');
    const values = Array.from(store.getState().grid!.layers.value);
    expect(values.filter((v) => v === 2.5)).toHaveLength(2);
    expect(values[1 * 4 + 1]).toBe(2.5);
    expect(rects).toEqual([null, { row0: 0, col0: 0, rows: 4, cols: 4 }, { row0: 1, col0: 1, rows: 1, cols: 2 }]);
    expect(store.getState().victims.map((v) => v.id)).toEqual([1]);
  });

  it('asks for a resync on a gap, on a bad frame and before any snapshot', () => {
    const store = new ConsoleStore();
    expect(store.receiveFrame(encodeFrame('delta', 1, 0, 0, 1, 1, () => 0))).toBe('resync');
    store.receive(snapshot(3, 0));
    expect(store.receiveFrame(encodeFrame('delta', 5, 0, 0, 1, 1, () => 0))).toBe('resync');
    expect(store.receiveFrame(new ArrayBuffer(5))).toBe('resync');
    expect(store.getState().notices.at(-1)?.text).toMatch(/Bad grid frame: .*shorter/);
  });

  it('marks the map as re-fusing from a parameter change until the next snapshot', () => {
    const store = new ConsoleStore();
    store.receive(snapshot(1, 0));
    store.receive({ type: 'parameters', parameters: { touch_min: 5 }, changed_at: '2026-01-01T00:00:00Z', who: 'op', generation: 2 });
    expect(store.getState()).toMatchObject({ refusing: true, parameters: { touch_min: 5 }, fusedParameters: { touch_min: 2 } });
    store.receive({ ...snapshot(2, 0), parameters: { touch_min: 5 } } as StationMessage);
    expect(store.getState()).toMatchObject({ refusing: false, fusedParameters: { touch_min: 5 } });
  });

  it('starts each trail from the hello, then grows it only when the pose moves on', () => {
    const store = new ConsoleStore();
    store.receive({
      type: 'hello',
      protocol: 1,
      session: { id: 1 } as never,
      parameters: {},
      grid,
      value_bounds: [-2, 3],
      map: null,
      robots: [],
      trails: { r1: [{ t_s: 0, x_m: 0, y_m: 0, yaw_rad: 0 }] },
    });
    const robot = (t_s: number) => ({
      type: 'robot' as const,
      robot: {
        robot: 'r1',
        mics_m: [
          [0, 0.1],
          [0, -0.1],
        ] as [[number, number], [number, number]],
        last_seen_at: null,
        batches: 1,
        missing_batches: 0,
        waiting_batches: 0,
        last_pose: { t_s, x_m: t_s, y_m: 0, yaw_rad: 0 },
      },
    });
    store.receive(robot(1));
    store.receive(robot(1));
    store.receive(robot(2));
    expect(store.getState().trails.r1?.map((p) => p.x_m)).toEqual([0, 1, 2]);
  });

  it('keeps its verdicts for undo, newest first out', () => {
    const store = new ConsoleStore();
    store.recordVerdict(3, 'confirm');
    store.recordVerdict(4, 'reject');
    expect(store.takeVerdict()).toEqual({ victimId: 4, kind: 'reject' });
    expect(store.takeVerdict()).toEqual({ victimId: 3, kind: 'confirm' });
    expect(store.takeVerdict()).toBeNull();
  });
});

describe('shownVictims', () => {
  const queued = (decision: QueuedDecision['decision'], sessionId = 1): QueuedDecision => ({
    key: String(Math.random()),
    sessionId,
    decision,
    queuedAt: '',
  });
  const session = { id: 1 } as never;

  it('sorts by confidence and applies the decisions still on their way', () => {
    const shown = shownVictims({
      session,
      victims: [victim(1, 0.2), victim(2, 0.9), victim(3, 0.5)],
      pending: [queued({ kind: 'confirm', victimId: 1 }), queued({ kind: 'patch', victimId: 3, notes: 'under slab' })],
    });
    expect(shown.map((v) => [v.id, v.status, v.unsent])).toEqual([
      [2, 'candidate', false],
      [3, 'candidate', true],
      [1, 'confirmed', true],
    ]);
    expect(shown.find((v) => v.id === 3)?.notes).toBe('under slab');
  });

  it('shows a victim added by hand before the station numbers it', () => {
    const shown = shownVictims({ session, victims: [], pending: [queued({ kind: 'add', x_m: 2, y_m: 3, notes: 'seen' })] });
    expect(shown).toHaveLength(1);
    expect(shown[0]).toMatchObject({ provisional: true, status: 'confirmed', x_m: 2, y_m: 3, id: -1 });
  });

  it('ignores decisions queued for another session', () => {
    const shown = shownVictims({ session, victims: [victim(1, 0.3)], pending: [queued({ kind: 'reject', victimId: 1 }, 2)] });
    expect(shown[0]).toMatchObject({ status: 'candidate', unsent: false });
  });
});
