/**
 * Before the browser tests: build the console, then start `earshot demo` (the station
 * plus its simulated robot, at high speed) on a free port with a fresh database. Tests
 * find it through EARSHOT_E2E_* variables; the returned teardown kills it.
 */
import { execFile } from 'node:child_process';
import { copyFileSync, existsSync, mkdirSync, mkdtempSync, readdirSync, rmSync, statSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { promisify } from 'node:util';
import type { FullConfig } from '@playwright/test';
import { demoTruth, FRONTEND_DIR, freePort, Station } from './support/station';

const run = promisify(execFile);

/** What the built console is made from (as the Makefile's `console` target has it). */
const CONSOLE_SOURCES = ['src', 'index.html', 'vite.config.ts', 'package-lock.json', '../shared-schema/parameters.schema.json'];

function newest(file: string): number {
  if (!existsSync(file)) return 0;
  const stat = statSync(file);
  if (!stat.isDirectory()) return stat.mtimeMs;
  return Math.max(stat.mtimeMs, ...readdirSync(file).map((name) => newest(path.join(file, name))));
}

/** Whether frontend/dist was built after every change to the console's sources. */
function consoleIsCurrent(): boolean {
  const built = path.join(FRONTEND_DIR, 'dist', 'index.html');
  if (!existsSync(built)) return false;
  return statSync(built).mtimeMs >= Math.max(...CONSOLE_SOURCES.map((name) => newest(path.join(FRONTEND_DIR, name))));
}

/** How much faster than real time the demo robot drives its route. */
export const DEMO_SPEED = 30;

export default async function globalSetup(config: FullConfig): Promise<() => Promise<void>> {
  const build = process.env.EARSHOT_E2E_BUILD ?? 'auto';
  if (build === '1' || (build === 'auto' && !consoleIsCurrent())) {
    const started = Date.now();
    try {
      await run(process.execPath, [path.join(FRONTEND_DIR, 'node_modules/vite/bin/vite.js'), 'build', '--logLevel', 'warn'], {
        cwd: FRONTEND_DIR,
        timeout: 180_000,
      });
    } catch (error) {
      const failure = error as { stdout?: string; stderr?: string };
      throw new Error(`building the console (vite build) failed:\n${failure.stdout ?? ''}${failure.stderr ?? ''}`);
    }
    console.log(`e2e: built the console into frontend/dist in ${((Date.now() - started) / 1000).toFixed(1)} s`);
  } else {
    console.log('e2e: frontend/dist is current (EARSHOT_E2E_BUILD=1 rebuilds it)');
  }

  const tmp = mkdtempSync(path.join(os.tmpdir(), 'earshot-e2e-'));
  const truth = await demoTruth();
  const station = new Station({
    mode: 'demo',
    db: path.join(tmp, 'demo.db'),
    port: await freePort(),
    log: path.join(tmp, 'demo-station.log'),
    speed: DEMO_SPEED,
  });
  await station.start();
  console.log(`e2e: earshot demo ×${DEMO_SPEED} on ${station.url} (pid ${station.pid}), files in ${tmp}`);

  // Read by the tests' fixtures (workers inherit the runner's environment).
  process.env.EARSHOT_E2E_URL = station.url;
  process.env.EARSHOT_E2E_TMP = tmp;
  process.env.EARSHOT_E2E_TRUTH = JSON.stringify(truth);

  const outputDir = config.projects[0]?.outputDir ?? path.join(FRONTEND_DIR, 'test-results');
  return async () => {
    await station.kill();
    // The stations' logs stay with the test results.
    const logs = path.join(outputDir, 'station-logs');
    mkdirSync(logs, { recursive: true });
    for (const name of readdirSync(tmp)) if (name.endsWith('.log')) copyFileSync(path.join(tmp, name), path.join(logs, name));
    if (process.env.EARSHOT_E2E_KEEP !== '1') rmSync(tmp, { recursive: true, force: true });
  };
}
