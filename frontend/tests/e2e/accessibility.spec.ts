/**
 * The console for a colour-blind operator and a screen reader: axe-core's WCAG 2 A/AA
 * rules (names, roles, contrast) on the sessions page and on a live session's tabs.
 */
import AxeBuilder from '@axe-core/playwright';
import type { Page } from '@playwright/test';
import { expect, openSession, test } from './support/fixtures';

async function violations(page: Page): Promise<string[]> {
  const results = await new AxeBuilder({ page })
    .withTags(['wcag2a', 'wcag2aa'])
    // The map canvas is an image of the sound map: its colours carry no text to contrast.
    .exclude('[data-testid="map-canvas"]')
    .analyze();
  expect(results.passes.length, 'axe checked nothing').toBeGreaterThan(10);
  return results.violations.map(
    (v) => `${v.id} (${v.impact ?? 'unknown'}): ${v.help}: ${v.nodes.map((n) => n.target.join(' ')).join(', ')}`,
  );
}

test('the sessions page and every tab of a live session pass WCAG 2 AA checks', async ({ page, demoSession }) => {
  await page.goto('/');
  await expect(page.getByRole('heading', { name: 'Sessions' })).toBeVisible();
  expect(await violations(page)).toEqual([]);

  await openSession(page, demoSession);
  await expect(page.getByRole('list', { name: 'Victims by confidence' }).getByRole('listitem').first()).toBeVisible({
    timeout: 60_000,
  });
  expect(await violations(page)).toEqual([]);
  await page.getByRole('button', { name: /^Select victim/ }).first().click();
  expect(await violations(page)).toEqual([]);
  for (const tab of ['Parameters', 'Robots & exports']) {
    await page.getByRole('tab', { name: tab }).click();
    expect(await violations(page), `the ${tab} tab`).toEqual([]);
  }
});
