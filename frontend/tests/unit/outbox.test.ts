// The outbox against a real HTTP server on 127.0.0.1 that plays a station going away and back.
import { createServer, type Server } from 'node:http';
import type { AddressInfo } from 'node:net';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { StationApi } from '../../src/lib/api';
import { Outbox, OUTBOX_KEY, type QueuedDecision } from '../../src/lib/outbox';

let server: Server;
let base = '';
let mode: 'up' | 'down' | 'refuse' = 'up';
const received: { method: string; url: string; body: string; auth: string | undefined }[] = [];

beforeAll(async () => {
  server = createServer((request, response) => {
    let body = '';
    request.on('data', (chunk: Buffer) => (body += chunk.toString()));
    request.on('end', () => {
      if (mode === 'down') {
        response.writeHead(503).end();
        return;
      }
      if (mode === 'refuse') {
        response.writeHead(404, { 'Content-Type': 'application/json' }).end(JSON.stringify({ detail: 'no victim 9 in session 1' }));
        return;
      }
      received.push({ method: request.method ?? '', url: request.url ?? '', body, auth: request.headers.authorization });
      const id = Number(/victims\/(\d+)/.exec(request.url ?? '')?.[1] ?? 77);
      response.writeHead(200, { 'Content-Type': 'application/json' }).end(JSON.stringify({ id, status: 'confirmed' }));
    });
  });
  await new Promise<void>((resolve) => server.listen(0, '127.0.0.1', resolve));
  base = `http://127.0.0.1:${(server.address() as AddressInfo).port}`;
});
afterAll(() => new Promise<void>((resolve) => server.close(() => resolve())));

class MemoryStorage {
  items = new Map<string, string>();
  getItem(key: string) {
    return this.items.get(key) ?? null;
  }
  setItem(key: string, value: string) {
    this.items.set(key, value);
  }
}

function outbox(storage: MemoryStorage, token: string | null = null) {
  const events = { sent: [] as number[], refused: [] as string[], sizes: [] as number[] };
  const box = new Outbox(new StationApi(base, () => token), storage, {
    changed: (queue: readonly QueuedDecision[]) => events.sizes.push(queue.length),
    sent: (_item, victim) => events.sent.push(victim.id),
    refused: (_item, reason) => events.refused.push(reason),
  });
  return { box, events };
}

describe('Outbox', () => {
  it('sends decisions in order, with the operator token', async () => {
    mode = 'up';
    received.length = 0;
    const { box, events } = outbox(new MemoryStorage(), 'secret');
    box.push(1, { kind: 'confirm', victimId: 3 });
    box.push(1, { kind: 'patch', victimId: 3, notes: 'knocking' });
    box.push(1, { kind: 'add', x_m: 1.5, y_m: 2, notes: 'on camera' });
    await box.flush();
    await expect.poll(() => events.sent.length).toBe(3);
    expect(received.map((r) => `${r.method} ${r.url}`)).toEqual([
      'POST /api/sessions/1/victims/3/confirm',
      'PATCH /api/sessions/1/victims/3',
      'POST /api/sessions/1/victims',
    ]);
    expect(JSON.parse(received[1]!.body)).toEqual({ notes: 'knocking' });
    expect(JSON.parse(received[2]!.body)).toEqual({ x_m: 1.5, y_m: 2, notes: 'on camera' });
    expect(received.every((r) => r.auth === 'Bearer secret')).toBe(true);
    expect(box.pending).toHaveLength(0);
  });

  it('keeps what the station cannot take, across a reload, and sends it when it is back', async () => {
    mode = 'down';
    received.length = 0;
    const storage = new MemoryStorage();
    const first = outbox(storage);
    first.box.push(1, { kind: 'reject', victimId: 5 });
    await first.box.flush();
    expect(first.box.pending).toHaveLength(1);
    expect(JSON.parse(storage.getItem(OUTBOX_KEY)!)).toHaveLength(1);

    const reloaded = outbox(storage);
    expect(reloaded.box.pending.map((q) => q.decision)).toEqual([{ kind: 'reject', victimId: 5 }]);
    mode = 'up';
    await reloaded.box.flush();
    expect(reloaded.events.sent).toEqual([5]);
    expect(received.map((r) => r.url)).toEqual(['/api/sessions/1/victims/5/reject']);
    expect(JSON.parse(storage.getItem(OUTBOX_KEY)!)).toEqual([]);
  });

  it('drops a decision the station refuses, saying why, and goes on with the next', async () => {
    mode = 'refuse';
    const { box, events } = outbox(new MemoryStorage());
    box.push(1, { kind: 'confirm', victimId: 9 });
    await expect.poll(() => events.refused).toEqual(['no victim 9 in session 1']);
    expect(box.pending).toHaveLength(0);
  });

  it('keeps a decision when nothing listens at the address at all', async () => {
    const storage = new MemoryStorage();
    const box = new Outbox(new StationApi('http://127.0.0.1:9'), storage, { changed() {}, sent() {}, refused() {} });
    box.push(2, { kind: 'undo', victimId: 1 });
    await box.flush();
    expect(box.pending).toHaveLength(1);
  });
});
