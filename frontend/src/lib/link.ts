/**
 * The console's WebSocket to the station: hello, a snapshot, then deltas and messages.
 *
 * A gap in the deltas' sequence asks for a resync. A lost socket is reopened with growing
 * waits (the station may be restarting); until its new hello and snapshot arrive the
 * console says it is not live, so that a stale map is never shown as the current one.
 */
import type { StationMessage } from './contracts';
import type { ConsoleStore } from './store';
import { measure } from './timing';

/** Waits before reconnecting, ms: the last one repeats. */
export const RECONNECT_DELAYS_MS = [250, 500, 1000, 2000, 4000];

export class StationLink {
  private socket: WebSocket | null = null;
  private attempts = 0;
  private timer: ReturnType<typeof setTimeout> | null = null;
  private closed = false;

  constructor(
    private readonly url: string,
    private readonly store: ConsoleStore,
    /** Called each time the stream is live again (hello and a full snapshot). */
    private readonly onLive: () => void = () => {},
  ) {}

  open(): void {
    this.closed = false;
    this.connect();
  }

  close(): void {
    this.closed = true;
    if (this.timer !== null) clearTimeout(this.timer);
    this.socket?.close();
    this.socket = null;
  }

  /** Ask the station for a fresh snapshot. */
  resync(): void {
    if (this.socket?.readyState === WebSocket.OPEN) this.socket.send(JSON.stringify({ type: 'resync' }));
  }

  private connect(): void {
    // While retrying it stays "offline": only the first attempt is "connecting".
    if (this.attempts === 0) this.store.setConnection('connecting');
    const socket = new WebSocket(this.url);
    socket.binaryType = 'arraybuffer';
    this.socket = socket;
    socket.onmessage = (event: MessageEvent<string | ArrayBuffer>) => {
      if (typeof event.data === 'string') {
        this.text(event.data);
        return;
      }
      // Applying a binary frame (decode, cells, pixel buffers): the e2e tests read this.
      const started = performance.now();
      const verdict = this.store.receiveFrame(event.data);
      measure('earshot:frame', started);
      if (verdict === 'resync') {
        this.resync();
      } else {
        this.maybeLive();
      }
    };
    socket.onclose = (event) => {
      if (this.socket !== socket) return;
      this.socket = null;
      this.store.setConnection('offline');
      if (event.code === 4404) {
        this.store.notify('error', 'The station has no such session.');
        return;
      }
      if (!this.closed) this.retry();
    };
  }

  private text(data: string): void {
    let message: StationMessage;
    try {
      message = JSON.parse(data) as StationMessage;
    } catch {
      this.store.notify('error', 'The station sent a message that is not JSON.');
      return;
    }
    this.store.receive(message);
    if (message.type === 'snapshot' && message.frames === 0) this.maybeLive();
  }

  private maybeLive(): void {
    const { grid, connection } = this.store.getState();
    if (connection !== 'live' && grid?.complete) {
      this.attempts = 0;
      this.store.setConnection('live');
      this.onLive();
    }
  }

  private retry(): void {
    const delay = RECONNECT_DELAYS_MS[Math.min(this.attempts, RECONNECT_DELAYS_MS.length - 1)]!;
    this.attempts += 1;
    this.timer = setTimeout(() => {
      this.timer = null;
      if (!this.closed) this.connect();
    }, delay);
  }
}
