/**
 * The console's state: what the station said over the stream, what the operator did, and
 * how the link stands. One store, changed only by its methods, read by React through
 * `useSyncExternalStore`; the grid's cells live in a `SoundGrid` beside it (too large to
 * copy per message), announced by `gridVersion`.
 */
import type { LadarMapOut, RaysMessage, StationMessage } from './contracts';
import type { RobotOut, SessionOut, Victim } from './api';
import { decodeFrame, FrameError } from './frames';
import { type CellRect, SoundGrid } from './grid';
import type { QueuedDecision } from './outbox';

/** How the console's link to the station stands. */
export type Connection = 'connecting' | 'live' | 'offline';

export interface TrailPoint {
  x_m: number;
  y_m: number;
  t_s: number;
}

export interface Notice {
  id: number;
  level: 'info' | 'error';
  text: string;
}

export interface ConsoleState {
  session: SessionOut | null;
  connection: Connection;
  /** When the map last heard from the station (ms since the epoch). */
  lastHeardAt: number | null;
  parameters: Record<string, unknown>;
  /** The parameters the map on screen was fused with. */
  fusedParameters: Record<string, unknown>;
  /** The station is re-fusing: parameters or the LADAR map changed, no snapshot yet. */
  refusing: boolean;
  map: LadarMapOut | null;
  robots: Record<string, RobotOut>;
  trails: Record<string, TrailPoint[]>;
  rays: Record<string, RaysMessage>;
  /** The victims as the station last listed them. */
  victims: Victim[];
  /** Decisions sent or waiting to be sent, oldest first. */
  pending: readonly QueuedDecision[];
  /** The console's own verdicts, newest last: what "Undo" takes back. */
  verdicts: { victimId: number; kind: 'confirm' | 'reject' }[];
  selected: number | null;
  grid: SoundGrid | null;
  gridVersion: number;
  notices: Notice[];
}

/** Trail points kept per robot. */
export const TRAIL_POINTS = 2000;

export function initialState(): ConsoleState {
  return {
    session: null,
    connection: 'connecting',
    lastHeardAt: null,
    parameters: {},
    fusedParameters: {},
    refusing: false,
    map: null,
    robots: {},
    trails: {},
    rays: {},
    victims: [],
    pending: [],
    verdicts: [],
    selected: null,
    grid: null,
    gridVersion: 0,
    notices: [],
  };
}

/** What the link must do after a frame: nothing, or ask for a fresh snapshot. */
export type FrameVerdict = 'ok' | 'resync';

type Listener = () => void;
type RectListener = (rect: CellRect | null) => void;

let noticeId = 0;

export class ConsoleStore {
  private state: ConsoleState = initialState();
  private readonly listeners = new Set<Listener>();
  private readonly rectListeners = new Set<RectListener>();

  subscribe = (listener: Listener): (() => void) => {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  };

  getState = (): ConsoleState => this.state;

  /** Called with each changed rectangle of the grid, or null when the grid was replaced. */
  onCells(listener: RectListener): () => void {
    this.rectListeners.add(listener);
    return () => this.rectListeners.delete(listener);
  }

  private set(patch: Partial<ConsoleState>): void {
    this.state = { ...this.state, ...patch };
    for (const listener of this.listeners) listener();
  }

  /** The link's state changed. Going offline keeps the map, shown as not live. */
  setConnection(connection: Connection): void {
    if (connection !== this.state.connection) this.set({ connection });
  }

  setSession(session: SessionOut | null): void {
    if (session?.id !== this.state.session?.id) {
      this.state = { ...initialState(), pending: this.state.pending, notices: this.state.notices };
    }
    this.set({ session });
  }

  /** A JSON message of the stream. */
  receive(message: StationMessage): void {
    const heard = { lastHeardAt: Date.now() };
    switch (message.type) {
      case 'hello':
        this.set({
          ...heard,
          session: message.session,
          parameters: message.parameters,
          map: message.map,
          robots: Object.fromEntries(message.robots.map((r) => [r.robot, r])),
          trails: Object.fromEntries(
            Object.entries(message.trails).map(([robot, poses]) => [robot, poses.map(pointOf)]),
          ),
        });
        return;
      case 'snapshot': {
        const grid = new SoundGrid(message.grid, message.value_bounds, message.seq, message.frames);
        this.set({
          ...heard,
          grid,
          gridVersion: this.state.gridVersion + 1,
          fusedParameters: message.parameters,
          refusing: false,
          victims: message.victims,
        });
        for (const listener of this.rectListeners) listener(null);
        return;
      }
      case 'robot': {
        const robot = message.robot;
        const trail = this.state.trails[robot.robot] ?? [];
        const pose = robot.last_pose;
        const last = trail[trail.length - 1];
        const moved = pose !== null && (last === undefined || last.t_s !== pose.t_s);
        this.set({
          ...heard,
          robots: { ...this.state.robots, [robot.robot]: robot },
          trails: moved
            ? { ...this.state.trails, [robot.robot]: [...trail, pointOf(pose)].slice(-TRAIL_POINTS) }
            : this.state.trails,
        });
        return;
      }
      case 'rays':
        this.set({ ...heard, rays: { ...this.state.rays, [message.robot]: message } });
        return;
      case 'victims':
        this.set({ ...heard, victims: message.victims });
        return;
      case 'parameters':
        this.set({ ...heard, parameters: message.parameters, refusing: true });
        return;
      case 'map':
        this.set({ ...heard, map: message.map, refusing: true });
        return;
      case 'decision':
        this.set(heard);
        return;
      case 'error':
        this.notify('error', `Station: ${message.detail}`);
        return;
    }
  }

  /** A binary frame of the stream; says whether the console must ask for a resync. */
  receiveFrame(buffer: ArrayBuffer): FrameVerdict {
    const grid = this.state.grid;
    if (grid === null) return 'resync';
    let outcome;
    try {
      outcome = grid.apply(decodeFrame(buffer));
    } catch (error) {
      if (error instanceof FrameError) {
        this.notify('error', `Bad grid frame: ${error.message}`);
        return 'resync';
      }
      throw error;
    }
    if (outcome.kind === 'gap') return 'resync';
    if (outcome.kind === 'applied') {
      for (const listener of this.rectListeners) listener(outcome.rect);
      if (outcome.complete || this.state.lastHeardAt === null) {
        this.state = { ...this.state, lastHeardAt: Date.now() };
      }
    }
    return 'ok';
  }

  setPending(pending: readonly QueuedDecision[]): void {
    this.set({ pending: [...pending] });
  }

  /** The station answered a decision: show its victim as the station has it. */
  victimUpdated(victim: Victim): void {
    const others = this.state.victims.filter((v) => v.id !== victim.id);
    this.set({ victims: [...others, victim] });
  }

  /** Remember a verdict of this console's, for Undo. */
  recordVerdict(victimId: number, kind: 'confirm' | 'reject'): void {
    this.set({ verdicts: [...this.state.verdicts, { victimId, kind }].slice(-50) });
  }

  /** Put back the verdicts kept from before a reload. */
  restoreVerdicts(verdicts: ConsoleState['verdicts']): void {
    this.set({ verdicts: verdicts.slice(-50) });
  }

  /** Take the newest verdict off the Undo list. */
  takeVerdict(): { victimId: number; kind: 'confirm' | 'reject' } | null {
    const last = this.state.verdicts[this.state.verdicts.length - 1];
    if (last === undefined) return null;
    this.set({ verdicts: this.state.verdicts.slice(0, -1) });
    return last;
  }

  select(victimId: number | null): void {
    if (victimId !== this.state.selected) this.set({ selected: victimId });
  }

  notify(level: Notice['level'], text: string): void {
    noticeId += 1;
    this.set({ notices: [...this.state.notices, { id: noticeId, level, text }].slice(-5) });
  }

  dismiss(id: number): void {
    this.set({ notices: this.state.notices.filter((n) => n.id !== id) });
  }
}

function pointOf(pose: { x_m: number; y_m: number; t_s: number }): TrailPoint {
  return { x_m: pose.x_m, y_m: pose.y_m, t_s: pose.t_s };
}

/** A victim as the console shows it: the station's, with the decisions still on their way. */
export interface ShownVictim extends Victim {
  /** A decision about it has not reached the station yet. */
  unsent: boolean;
  /** Added by hand, not yet given an id by the station (the id shown is negative). */
  provisional: boolean;
}

/** The victims to list and draw, most confident first, pending decisions applied. */
export function shownVictims(state: Pick<ConsoleState, 'victims' | 'pending' | 'session'>): ShownVictim[] {
  const shown = new Map<number, ShownVictim>(
    state.victims.map((v) => [v.id, { ...v, unsent: false, provisional: false }]),
  );
  let provisionalId = 0;
  for (const { sessionId, decision } of state.pending) {
    if (state.session !== null && sessionId !== state.session.id) continue;
    if (decision.kind === 'add') {
      provisionalId -= 1;
      shown.set(provisionalId, {
        id: provisionalId,
        status: 'confirmed',
        x_m: decision.x_m,
        y_m: decision.y_m,
        confidence: 0,
        covariance_m2: [
          [0, 0],
          [0, 0],
        ],
        area_m2: 0,
        observations: 0,
        robots: [],
        first_heard_s: null,
        last_heard_s: null,
        notes: decision.notes,
        signs_of_life: { sound: false, visual: true, heat: null, co2: null, motion: null },
        unsent: true,
        provisional: true,
      });
      continue;
    }
    const victim = shown.get(decision.victimId);
    if (victim === undefined) continue;
    victim.unsent = true;
    if (decision.kind === 'confirm') victim.status = 'confirmed';
    else if (decision.kind === 'reject') victim.status = 'rejected';
    else if (decision.kind === 'patch') {
      if (decision.notes !== undefined) victim.notes = decision.notes;
      if (decision.signs_of_life !== undefined) {
        victim.signs_of_life = { ...victim.signs_of_life, ...decision.signs_of_life };
      }
    }
  }
  return [...shown.values()].sort((a, b) => b.confidence - a.confidence || a.id - b.id);
}
