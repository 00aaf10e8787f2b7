/**
 * Real stations for the browser tests: `earshot demo` or `earshot serve` in a subprocess
 * on 127.0.0.1 and a free port, serving the built console at `/`, stopped with SIGKILL.
 */
import { type ChildProcess, execFile, spawn } from 'node:child_process';
import { existsSync, mkdirSync, openSync, closeSync, readFileSync } from 'node:fs';
import { createServer } from 'node:net';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { promisify } from 'node:util';

const run = promisify(execFile);

export const FRONTEND_DIR = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../../..');
export const BACKEND_DIR = path.resolve(FRONTEND_DIR, '../backend');
export const CONSOLE_DIR = path.join(FRONTEND_DIR, 'dist');
const HELPER = path.join(FRONTEND_DIR, 'tests/e2e/support/station_helper.py');

/** A program of the backend's environment: its venv's script, else through `uv run`. */
function backendCommand(program: 'earshot' | 'python'): string[] {
  const venv = process.env.UV_PROJECT_ENVIRONMENT ?? path.join(BACKEND_DIR, '.venv');
  const direct = path.join(venv, 'bin', program);
  if (existsSync(direct)) return [direct];
  return ['uv', 'run', '--frozen', '--project', BACKEND_DIR, program];
}

const backendEnv = (): NodeJS.ProcessEnv => ({
  ...process.env,
  UV_PYTHON_DOWNLOADS: 'never',
  EARSHOT_CONSOLE_DIR: CONSOLE_DIR,
  PYTHONUNBUFFERED: '1',
});

/** A free TCP port on 127.0.0.1. */
export function freePort(): Promise<number> {
  return new Promise((resolve, reject) => {
    const server = createServer();
    server.unref();
    server.on('error', reject);
    server.listen(0, '127.0.0.1', () => {
      const address = server.address();
      const port = typeof address === 'object' && address !== null ? address.port : 0;
      server.close(() => resolve(port));
    });
  });
}

export interface StationOptions {
  /** `demo` (the station plus the simulated robot) or `serve` (the station alone). */
  mode: 'demo' | 'serve';
  db: string;
  port: number;
  log: string;
  /** The demo robot's speed-up (demo only). */
  speed?: number;
}

/** One station process. Same db and port after a kill: the same station, restarted. */
export class Station {
  private child: ChildProcess | null = null;
  private exited: Promise<void> = Promise.resolve();

  constructor(readonly options: StationOptions) {}

  get url(): string {
    return `http://127.0.0.1:${this.options.port}`;
  }

  get pid(): number | null {
    return this.child?.pid ?? null;
  }

  /** Start it and wait until `/api/health` answers and `/` serves the built console. */
  async start(timeoutMs = 60_000): Promise<void> {
    if (this.child !== null) throw new Error(`the station on ${this.url} is already running`);
    const { mode, db, port, log, speed } = this.options;
    mkdirSync(path.dirname(db), { recursive: true });
    const args = [mode, '--db', db, '--port', String(port)];
    if (mode === 'demo') args.push('--speed', String(speed ?? 30));
    const [program, ...pre] = backendCommand('earshot');
    const out = openSync(log, 'a');
    // Its own process group, so that a `uv run` wrapper and its Python die together.
    const child = spawn(program!, [...pre, ...args], {
      cwd: BACKEND_DIR,
      env: backendEnv(),
      stdio: ['ignore', out, out],
      detached: true,
    });
    closeSync(out);
    this.child = child;
    const failed: { error: Error | null } = { error: null };
    this.exited = new Promise((resolve) => {
      child.once('exit', () => resolve());
      child.once('error', (error) => {
        failed.error = error;
        resolve();
      });
    });
    const deadline = Date.now() + timeoutMs;
    while (Date.now() < deadline) {
      if (failed.error !== null) {
        this.child = null;
        throw new Error(`cannot run ${[program, ...pre].join(' ')}: ${failed.error.message}`);
      }
      if (child.exitCode !== null || child.signalCode !== null) {
        this.child = null;
        throw new Error(`earshot ${mode} on port ${port} exited at start; its log (${log}):\n${tail(log)}`);
      }
      if (await answers(`${this.url}/api/health`)) {
        await this.checkConsole();
        return;
      }
      await sleep(100);
    }
    await this.kill();
    throw new Error(`earshot ${mode} on port ${port} did not answer /api/health in ${timeoutMs} ms:\n${tail(log)}`);
  }

  /** The station must serve the built console at `/` (the real thing, not a dev server). */
  private async checkConsole(): Promise<void> {
    const response = await fetch(`${this.url}/`);
    const body = await response.text();
    if (!response.ok || !body.includes('id="root"')) {
      throw new Error(
        `the station on ${this.url} does not serve the built console at / (${response.status}):\n` +
          body.slice(0, 500),
      );
    }
  }

  /** SIGKILL, as a crash or a power cut would stop it; resolves once it is gone. */
  async kill(): Promise<void> {
    const child = this.child;
    if (child === null || child.pid === undefined) return;
    this.child = null;
    if (child.exitCode === null && child.signalCode === null) {
      try {
        process.kill(-child.pid, 'SIGKILL');
      } catch {
        child.kill('SIGKILL');
      }
    }
    await this.exited;
  }
}

async function answers(url: string): Promise<boolean> {
  try {
    const response = await fetch(url, { signal: AbortSignal.timeout(2000) });
    return response.ok;
  } catch {
    return false;
  }
}

/** Wait until a station answers no more (its port is closed). */
export async function waitDown(url: string, timeoutMs = 10_000): Promise<void> {
  const deadline = Date.now() + timeoutMs;
  while (Date.now() < deadline) {
    if (!(await answers(`${url}/api/health`))) return;
    await sleep(100);
  }
  throw new Error(`${url} still answers ${timeoutMs} ms after it was killed`);
}

export function sleep(ms: number): Promise<void> {
  return new Promise((resolve) => setTimeout(resolve, ms));
}

function tail(file: string, chars = 3000): string {
  try {
    return readFileSync(file, 'utf8').slice(-chars);
  } catch {
    return '(no log)';
  }
}

async function helper(args: string[], timeoutMs: number): Promise<string> {
  const [program, ...pre] = backendCommand('python');
  try {
    const { stdout } = await run(program!, [...pre, HELPER, ...args], {
      cwd: BACKEND_DIR,
      env: backendEnv(),
      timeout: timeoutMs,
      maxBuffer: 16 * 1024 * 1024,
    });
    return stdout;
  } catch (error) {
    const failure = error as { stderr?: string; message?: string };
    throw new Error(`station_helper.py ${args.join(' ')} failed: ${failure.message ?? ''}\n${failure.stderr ?? ''}`);
  }
}

/** A simulated victim of the demo mission. */
export interface TruthVictim {
  name: string;
  x_m: number;
  y_m: number;
}

/** Where the demo's victims are, from the backend's own demo mission. */
export async function demoTruth(): Promise<TruthVictim[]> {
  return JSON.parse(await helper(['truth'], 60_000)) as TruthVictim[];
}

/**
 * A new session called `name` on the station at `url`, fed the demo robot's whole route
 * (its map, poses and observations over HTTP); resolves with its id once it is all in.
 */
export async function feedDemoSession(url: string, name: string): Promise<number> {
  const out = await helper(['feed', url, name], 120_000);
  return (JSON.parse(out.trim().split('\n').pop() ?? '{}') as { session: number }).session;
}
