/**
 * The demo mission in the console: the session opens from the sessions page, the sound
 * heatmap shows over the LADAR map, and the candidates lie near the simulated victims.
 */
import {
  DEMO_SESSION_NAME,
  expect,
  keepFrame,
  listedVictims,
  mapCanvas,
  nearestTruth,
  pixelCounts,
  pixelsChangedSince,
  screenshot,
  test,
  truth,
  victimList,
  victimsOf,
} from './support/fixtures';

/** How close a candidate must be to a simulated victim, m. */
const NEAR_M = 0.75;
/** Fewest pixels the heat layer must colour (the canvas is about 880 × 640). */
const HEAT_PIXELS_MIN = 200;

test('the demo session opens from the sessions page and its map shows the heatmap', async ({ page, demoSession }, testInfo) => {
  await page.goto('/');
  await expect(page.getByRole('heading', { name: 'Sessions' })).toBeVisible();
  const open = page.getByRole('button', { name: `Open ${DEMO_SESSION_NAME}` });
  await expect(open, 'the sessions page does not list the demo session').toBeVisible({ timeout: 30_000 });
  await screenshot(page, testInfo, 'sessions-page');

  await open.click();
  await expect(page).toHaveURL(new RegExp(`#/sessions/${demoSession}$`));
  await expect(page.getByRole('heading', { level: 1, name: DEMO_SESSION_NAME })).toBeVisible();
  await expect(page.getByRole('status', { name: 'Connection' })).toHaveText('Live', { timeout: 60_000 });
  await expect(mapCanvas(page)).toBeVisible();

  // The robot's route lands in the map: wait for the heat layer's colours.
  await expect
    .poll(async () => (await pixelCounts(page)).warm, {
      message: 'the map canvas never showed heatmap pixels',
      timeout: 90_000,
    })
    .toBeGreaterThan(HEAT_PIXELS_MIN);
  const withHeat = await pixelCounts(page);
  expect(withHeat.background, 'the canvas is all background').toBeLessThan(withHeat.width * withHeat.height);

  // The heat layer is what colours them: off, they go; on again, they come back.
  await keepFrame(page, 'heat-on');
  const heatToggle = page.getByRole('group', { name: 'Layers' }).getByRole('checkbox', { name: 'Sound heatmap' });
  await heatToggle.uncheck();
  await expect
    .poll(() => pixelsChangedSince(page, 'heat-on'), { message: 'turning the heat layer off changed no pixel' })
    .toBeGreaterThan(HEAT_PIXELS_MIN);
  const withoutHeat = await pixelCounts(page);
  expect(withoutHeat.warm, 'heat colours remain with the heat layer off').toBeLessThan(withHeat.warm * 0.05);
  await heatToggle.check();
  await expect.poll(async () => (await pixelCounts(page)).warm).toBeGreaterThan(HEAT_PIXELS_MIN);
  console.log(
    `heatmap: ${withHeat.warm} heat pixels with the layer on, ${withoutHeat.warm} off ` +
      `(canvas ${withHeat.width}×${withHeat.height}, ${withHeat.background} background)`,
  );
});

test('candidates appear near the simulated victims', async ({ page, request, demoSession }, testInfo) => {
  const victims = truth();
  expect(victims.length, 'the demo mission has no victims').toBeGreaterThan(0);
  await page.goto(`/#/sessions/${demoSession}`);
  await expect(page.getByRole('status', { name: 'Connection' })).toHaveText('Live', { timeout: 60_000 });

  // Wait (the robot drives its whole route) for a listed candidate close to a victim.
  await expect
    .poll(
      async () => Math.min(...(await listedVictims(page)).map((v) => nearestTruth(v.x_m, v.y_m, victims).distance_m)),
      { message: `no listed candidate came within ${NEAR_M} m of a simulated victim`, timeout: 90_000, intervals: [500] },
    )
    .toBeLessThan(NEAR_M);

  // The list shows the victims the station reports (same ids), once the route settles.
  const ids = (list: { id: number }[]) => list.map((v) => v.id).sort((a, b) => a - b).join(',');
  await expect
    .poll(async () => ids(await victimsOf(request, demoSession)) === ids(await listedVictims(page)), {
      message: 'the list never showed the victims the station reports',
      timeout: 30_000,
    })
    .toBe(true);

  const listed = await listedVictims(page);
  const report = victims.map((v) => {
    const nearest = Math.min(...listed.map((l) => Math.hypot(l.x_m - v.x_m, l.y_m - v.y_m)));
    return `${v.name} (${v.x_m}, ${v.y_m}): nearest candidate ${nearest.toFixed(2)} m`;
  });
  console.log(`candidates: ${listed.map((l) => `#${l.id} (${l.x_m}, ${l.y_m})`).join(', ')}\n  ${report.join('\n  ')}`);
  const near = listed.filter((l) => nearestTruth(l.x_m, l.y_m, victims).distance_m < NEAR_M);
  expect(near.length).toBeGreaterThan(0);

  // Every listed victim is a numbered marker on the map, its status written beside it.
  for (const v of listed) {
    await expect(page.getByRole('button', { name: new RegExp(`^Victim ${v.id}, (candidate|confirmed|rejected), confidence`) })).toBeVisible();
  }
  await expect(victimList(page)).toBeVisible();
  await screenshot(page, testInfo, 'live-map-with-candidates');
});
