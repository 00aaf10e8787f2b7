/**
 * Parameters, live: a change in the panel reaches the station, which re-fuses, and the
 * map on screen changes with it (its heat pixels, its legend's bounds, its candidate wash).
 */
import {
  expect,
  keepFrame,
  legendRange,
  openSession,
  ownDemoSession,
  pixelCounts,
  pixelsChangedSince,
  screenshot,
  test,
} from './support/fixtures';

interface ParametersOut {
  parameters: Record<string, unknown>;
  generation: number;
}

test('changing parameters re-fuses the map on screen', async ({ page, request }, testInfo) => {
  test.setTimeout(180_000);
  const sid = await ownDemoSession('e2e parameters');
  const params = async (): Promise<ParametersOut> => {
    const response = await request.get(`/api/sessions/${sid}/params`);
    expect(response.ok()).toBe(true);
    return (await response.json()) as ParametersOut;
  };
  const before = await params();
  expect(before.parameters.sensor_model, 'the demo session does not start with the default model').toBe('log-odds');

  await openSession(page, sid);
  await expect.poll(async () => (await pixelCounts(page)).warm, { message: 'no heatmap before the change' }).toBeGreaterThan(200);
  await page.getByRole('tab', { name: 'Parameters' }).click();
  const panel = page.getByRole('tabpanel');
  await expect(panel.getByRole('heading', { name: 'Parameters' })).toBeVisible();
  await expect(panel.getByRole('status')).toHaveText('Map up to date');
  await screenshot(page, testInfo, 'parameters-panel');
  await keepFrame(page, 'start');

  // The touch threshold, typed in and sent on Enter: at its maximum no cell passes the candidate
  // filters, and the triangulation layer's candidate wash goes.
  await page.getByRole('group', { name: 'Layers' }).getByRole('checkbox', { name: 'True triangulation' }).check();
  await expect.poll(() => pixelsChangedSince(page, 'start')).toBeGreaterThan(0);
  await page.waitForFunction(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
  await keepFrame(page, 'touch-default');
  const touch = panel.getByRole('textbox', { name: /^Touch threshold/ });
  await touch.fill('1000');
  await touch.press('Enter');
  await expect.poll(async () => (await params()).parameters.touch_min, { message: 'the station never got touch_min=1000' }).toBe(1000);
  await expect
    .poll(() => pixelsChangedSince(page, 'touch-default'), { message: 'Touch threshold 1000 left the candidate wash as it was' })
    .toBeGreaterThan(100);
  await expect(panel.locator('[data-param="touch_min"]')).toContainText('changed');
  // Its own Reset puts the default back, and the wash with it.
  await panel.getByRole('button', { name: /^Reset Touch threshold to / }).click();
  await expect.poll(async () => (await params()).parameters.touch_min).toBe(before.parameters.touch_min);
  await expect.poll(() => pixelsChangedSince(page, 'touch-default'), { message: 'the wash did not come back' }).toBeLessThan(100);
  await page.getByRole('group', { name: 'Layers' }).getByRole('checkbox', { name: 'True triangulation' }).uncheck();

  // The sensor model: the paper's clamped counts instead of log-odds.
  const legendBefore = await legendRange(page);
  await keepFrame(page, 'log-odds');
  const model = panel.getByRole('combobox', { name: /^Sensor model/ });
  await model.selectOption('paper');
  await expect
    .poll(async () => (await params()).parameters.sensor_model, { message: 'the station never got sensor_model=paper' })
    .toBe('paper');
  const after = (await params()).parameters;
  // The legend shows the paper model's bounds, PMIN … PMAX, once the re-fused map is in.
  await expect
    .poll(() => legendRange(page), { message: 'the heat legend never showed the paper model bounds' })
    .toEqual([after.value_min, after.value_max]);
  expect(legendBefore).not.toEqual([after.value_min, after.value_max]);
  await expect(panel.getByRole('status')).toHaveText('Map up to date', { timeout: 30_000 });
  await expect
    .poll(() => pixelsChangedSince(page, 'log-odds'), { message: 'the map looks the same under another sensor model' })
    .toBeGreaterThan(1000);
  await expect(panel.locator('[data-param="sensor_model"]')).toContainText('changed');
  await expect(panel.getByRole('button', { name: /^Reset all \(1\)$/ })).toBeEnabled();
  console.log(
    `sensor model log-odds → paper: legend ${legendBefore.join(' … ')} → ${String(after.value_min)} … ${String(after.value_max)}, ` +
      `${await pixelsChangedSince(page, 'log-odds')} pixels changed`,
  );

  // Reset all: back to the defaults at the station.
  await panel.getByRole('button', { name: /^Reset all/ }).click();
  await expect
    .poll(async () => {
      const now = (await params()).parameters;
      return now.sensor_model;
    })
    .toBe(before.parameters.sensor_model);
  await expect.poll(() => legendRange(page)).toEqual(legendBefore);
});
