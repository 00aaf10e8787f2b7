/**
 * The operator's decisions reach the station and stay: confirm from the list and from
 * the map marker's popup, a page reload, and reject and undo by keyboard.
 */
import {
  expect,
  listedVictims,
  openSession,
  ownDemoSession,
  screenshot,
  statusOf,
  test,
  victimList,
  victimRow,
  victimsOf,
} from './support/fixtures';

test('confirm from the list and from the map, survive a reload, reject and undo by keyboard', async ({ page, request }, testInfo) => {
  test.setTimeout(180_000);
  const sid = await ownDemoSession('e2e decisions');
  await expect
    .poll(async () => (await victimsOf(request, sid)).filter((v) => v.status === 'candidate').length, {
      message: 'the demo route left fewer than three candidates',
      timeout: 30_000,
    })
    .toBeGreaterThanOrEqual(3);
  await openSession(page, sid);
  await expect(victimList(page).getByRole('listitem')).toHaveCount((await victimsOf(request, sid)).length);

  // 1. Confirm the most confident candidate from the list.
  const [first, second] = await listedVictims(page);
  if (first === undefined || second === undefined) throw new Error('the list shows fewer than two victims');
  await page.getByRole('button', { name: `Confirm victim ${first.id}` }).click();
  await expect(victimRow(page, first.id)).toContainText('confirmed');
  await expect
    .poll(() => statusOf(request, sid, first.id), { message: `the station never reported victim ${first.id} confirmed` })
    .toBe('confirmed');
  await expect(victimRow(page, first.id)).not.toContainText('not yet sent');
  await expect(page.getByText(/waiting to be sent/)).toHaveCount(0);

  // 2. It is the station's state, not the page's: a reload shows it confirmed.
  await page.reload();
  await expect(page.getByRole('status', { name: 'Connection' })).toHaveText('Live', { timeout: 60_000 });
  await expect(victimRow(page, first.id)).toContainText('confirmed');
  await expect(page.getByRole('button', { name: `Confirm victim ${first.id}` })).toBeDisabled();

  // 3. Confirm another from its marker's popup on the map.
  const marker = page.getByRole('button', { name: new RegExp(`^Victim ${second.id}, candidate, confidence`) });
  await marker.click();
  const popup = page.getByRole('dialog', { name: `Victim ${second.id}` });
  await expect(popup).toBeVisible();
  await expect(popup).toContainText('candidate');
  await expect(victimRow(page, second.id)).toHaveAttribute('aria-current', 'true');
  await screenshot(page, testInfo, 'victim-selected-popup');
  await popup.getByRole('button', { name: 'Confirm' }).click();
  await expect(popup).toContainText('confirmed');
  await expect
    .poll(() => statusOf(request, sid, second.id), { message: `the station never reported victim ${second.id} confirmed` })
    .toBe('confirmed');
  await expect(page.getByRole('button', { name: new RegExp(`^Victim ${second.id}, confirmed`) })).toBeVisible();
  await page.keyboard.press('Escape');
  await expect(popup).toBeHidden();

  // 4. Keyboard: ↓ selects down the list (to a candidate), R rejects it, U undoes that.
  const count = (await listedVictims(page)).length;
  let selected: number | null = null;
  for (let step = 0; step < count && selected === null; step += 1) {
    await page.keyboard.press('ArrowDown');
    const current = victimList(page).locator('li[aria-current="true"]');
    await expect(current, 'ArrowDown selected no victim').toHaveCount(1);
    const id = Number(await current.getAttribute('data-victim-id'));
    if ((await statusOf(request, sid, id)) === 'candidate') selected = id;
  }
  if (selected === null) throw new Error('ArrowDown never reached a candidate');
  const vid = selected;
  await page.keyboard.press('r');
  await expect(victimRow(page, vid)).toContainText('rejected');
  await expect
    .poll(() => statusOf(request, sid, vid), { message: `R did not make the station reject victim ${vid}` })
    .toBe('rejected');
  await page.keyboard.press('u');
  await expect
    .poll(() => statusOf(request, sid, vid), { message: `U did not undo the rejection of victim ${vid} at the station` })
    .toBe('candidate');
  await expect(victimRow(page, vid)).toContainText('candidate');
  // The confirmations stand.
  expect(await statusOf(request, sid, first.id)).toBe('confirmed');
  expect(await statusOf(request, sid, second.id)).toBe('confirmed');
});
