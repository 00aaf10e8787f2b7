/**
 * A station restart is survived by the open page: killed, the console says it is not
 * live and keeps the operator's decision; started again (same database, same port), it
 * is live again, shows the map, and the decision reaches the station.
 */
import path from 'node:path';
import {
  connection,
  expect,
  listedVictims,
  openSession,
  ownDemoSession,
  pixelCounts,
  screenshot,
  statusOf,
  test,
  tmpDir,
  victimRow,
} from './support/fixtures';
import { freePort, Station, waitDown } from './support/station';

test('the open console survives a station restart, and a decision made meanwhile reaches it', async ({ page, request }, testInfo) => {
  test.setTimeout(240_000);
  // A station of this test's own: the others keep theirs.
  const station = new Station({
    mode: 'serve',
    db: path.join(tmpDir(), 'restart.db'),
    port: await freePort(),
    log: path.join(tmpDir(), 'restart-station.log'),
  });
  try {
    await station.start();
    const sid = await ownDemoSession('e2e restart', station.url);
    await openSession(page, sid, station.url);
    await expect.poll(async () => (await pixelCounts(page)).warm, { message: 'no heatmap before the restart' }).toBeGreaterThan(200);
    const victim = (await listedVictims(page))[0];
    if (victim === undefined) throw new Error('the restart session lists no victim');
    expect(await statusOf(request, sid, victim.id, station.url)).toBe('candidate');

    // Killed: the console says so, and keeps the map on screen marked as not live.
    await station.kill();
    await waitDown(station.url);
    await expect(connection(page), 'the connection badge never said the station was lost').toHaveText('Offline: reconnecting', {
      timeout: 30_000,
    });
    const stale = page.getByRole('status').filter({ hasText: /^Not live: map as of/ });
    await expect(stale).toBeVisible();
    expect((await pixelCounts(page)).warm, 'the stale map was cleared').toBeGreaterThan(200);

    // A decision made meanwhile shows at once and waits to be sent.
    await page.getByRole('button', { name: `Confirm victim ${victim.id}` }).click();
    await expect(victimRow(page, victim.id)).toContainText('confirmed (not yet sent)');
    await expect(page.getByRole('status').filter({ hasText: '1 decision waiting to be sent' })).toBeVisible();
    await screenshot(page, testInfo, 'offline-banner');

    // Back on the same port and database: live again, the map shown, the decision sent.
    await station.start();
    await expect(connection(page), 'the console never went live again').toHaveText('Live', { timeout: 60_000 });
    await expect(stale).toBeHidden();
    await expect.poll(async () => (await pixelCounts(page)).warm, { message: 'no heatmap after the restart' }).toBeGreaterThan(200);
    await expect
      .poll(() => statusOf(request, sid, victim.id, station.url), {
        message: 'the decision made while the station was down never reached it',
        timeout: 30_000,
      })
      .toBe('confirmed');
    await expect(page.getByText(/waiting to be sent/)).toHaveCount(0);
    await expect(victimRow(page, victim.id)).toContainText('confirmed');
    await expect(victimRow(page, victim.id)).not.toContainText('not yet sent');
    await screenshot(page, testInfo, 'live-after-restart');
  } finally {
    await station.kill();
  }
});
