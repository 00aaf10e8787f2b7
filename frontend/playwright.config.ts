/**
 * The console's end-to-end tests: Debian's Chromium, headless, against real stations
 * (`earshot demo` at high speed, started by tests/e2e/global-setup.ts, serving the built
 * console at `/`). Run: `npx playwright test` (or `npm run e2e`) in frontend/.
 *
 * The console is built first (vite build) when frontend/dist is older than its sources;
 * EARSHOT_E2E_BUILD=1 always builds it, EARSHOT_E2E_BUILD=0 never does.
 * EARSHOT_E2E_KEEP=1 keeps the stations' databases and logs (their directory is printed).
 */
import { defineConfig } from '@playwright/test';

const CI = !!process.env.CI;

export default defineConfig({
  testDir: './tests/e2e',
  testMatch: '**/*.spec.ts',
  outputDir: './test-results',
  globalSetup: './tests/e2e/global-setup.ts',
  // The machine has two cores: one browser, one test at a time.
  workers: 1,
  fullyParallel: false,
  forbidOnly: CI,
  retries: 0,
  timeout: 120_000,
  globalTimeout: 10 * 60_000,
  expect: { timeout: 15_000 },
  reporter: CI ? [['list'], ['html', { open: 'never', outputFolder: 'playwright-report' }]] : [['list']],
  use: {
    headless: true,
    viewport: { width: 1280, height: 800 },
    deviceScaleFactor: 1,
    colorScheme: 'dark',
    acceptDownloads: true,
    actionTimeout: 15_000,
    navigationTimeout: 30_000,
    trace: 'retain-on-failure',
    screenshot: 'only-on-failure',
    launchOptions: {
      executablePath: process.env.CHROMIUM_PATH ?? '/usr/bin/chromium',
      args: [
        '--no-sandbox',
        '--disable-background-networking',
        '--disable-component-update',
        '--disable-sync',
        '--no-first-run',
      ],
    },
  },
  projects: [{ name: 'chromium' }],
});
