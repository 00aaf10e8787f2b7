/**
 * The operator's decisions on their way to the station.
 *
 * A decision shows at once (the console applies it to what it displays) and is sent in
 * order. One the station cannot be reached for stays queued, in `localStorage` too, so
 * that neither a lost link nor a reloaded page drops it; it is sent again when the link
 * is back. One the station refuses (4xx) is taken off the queue and reported.
 */
import { ApiError, type SignsOfLife, type StationApi, type Victim } from './api';

export type Decision =
  | { kind: 'confirm' | 'reject' | 'undo'; victimId: number }
  | { kind: 'patch'; victimId: number; notes?: string; signs_of_life?: SignsOfLife }
  | { kind: 'add'; x_m: number; y_m: number; notes: string };

export interface QueuedDecision {
  key: string;
  sessionId: number;
  decision: Decision;
  queuedAt: string;
}

/** Where the queue is kept between page loads. */
export interface QueueStorage {
  getItem(key: string): string | null;
  setItem(key: string, value: string): void;
}

export const OUTBOX_KEY = 'earshot.outbox';

export interface OutboxEvents {
  /** The queue changed (queued, sent, refused). */
  changed(queue: readonly QueuedDecision[]): void;
  /** The station answered a decision with the victim after it. */
  sent(item: QueuedDecision, victim: Victim): void;
  /** The station refused a decision: it is dropped, with the station's reason. */
  refused(item: QueuedDecision, reason: string): void;
}

let counter = 0;

export class Outbox {
  private queue: QueuedDecision[];
  private sending: Promise<void> | null = null;

  constructor(
    private readonly api: StationApi,
    private readonly storage: QueueStorage | null,
    private readonly events: OutboxEvents,
  ) {
    this.queue = Outbox.load(storage);
  }

  private static load(storage: QueueStorage | null): QueuedDecision[] {
    try {
      const parsed: unknown = JSON.parse(storage?.getItem(OUTBOX_KEY) ?? '[]');
      return Array.isArray(parsed) ? (parsed as QueuedDecision[]) : [];
    } catch {
      return [];
    }
  }

  /** Decisions not yet accepted by the station, oldest first. */
  get pending(): readonly QueuedDecision[] {
    return this.queue;
  }

  /** Queue a decision and try to send it. */
  push(sessionId: number, decision: Decision): QueuedDecision {
    counter += 1;
    const item = { key: `${Date.now()}-${counter}`, sessionId, decision, queuedAt: new Date().toISOString() };
    this.queue.push(item);
    this.save();
    void this.flush();
    return item;
  }

  /** Send what is queued, in order, stopping at the first one the station cannot be reached for. */
  flush(): Promise<void> {
    this.sending ??= this.sendAll();
    return this.sending;
  }

  private async sendAll(): Promise<void> {
    try {
      await this.sendQueued();
    } finally {
      // Cleared in the same turn as the queue is found empty: a later push starts a new flush.
      this.sending = null;
    }
  }

  private async sendQueued(): Promise<void> {
    while (this.queue.length > 0) {
      const item = this.queue[0]!;
      let victim: Victim;
      try {
        victim = await this.send(item);
      } catch (error) {
        if (error instanceof ApiError && !error.unreachable) {
          this.queue.shift();
          this.save();
          this.events.refused(item, error.message);
          continue;
        }
        return;
      }
      this.queue.shift();
      this.save();
      this.events.sent(item, victim);
    }
  }

  private send({ sessionId, decision }: QueuedDecision): Promise<Victim> {
    switch (decision.kind) {
      case 'confirm':
      case 'reject':
      case 'undo':
        return this.api.judge(sessionId, decision.victimId, decision.kind);
      case 'patch': {
        const patch: { notes?: string; signs_of_life?: SignsOfLife } = {};
        if (decision.notes !== undefined) patch.notes = decision.notes;
        if (decision.signs_of_life !== undefined) patch.signs_of_life = decision.signs_of_life;
        return this.api.patchVictim(sessionId, decision.victimId, patch);
      }
      case 'add':
        return this.api.addVictim(sessionId, decision.x_m, decision.y_m, decision.notes);
    }
  }

  private save(): void {
    try {
      this.storage?.setItem(OUTBOX_KEY, JSON.stringify(this.queue));
    } catch {
      // A full or disabled storage leaves the queue in memory only; it is still sent.
    }
    this.events.changed(this.queue);
  }
}
