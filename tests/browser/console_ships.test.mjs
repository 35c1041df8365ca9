// Browser test (a): against a running deployment (the UNREP fleet at time scale 10, plus 200
// simulated AIS vessels from alongside-traffic), the console shows both ships in the plan view
// (window.alongsideConsole.drawn holds the leader's and the vessel's MMSIs, inside the canvas),
// the follower COORDINATING, the error and thrust plots updating (the states counter grows and
// the plots' pixels change), and the fleet list with the traffic, where 'not available' is shown
// as such and never as 511 deg or 102.3 kn. Screenshots: console_overview.png, console_plan.png,
// console_fleet.png.

import {
  assert, figure, hooks, launchBrowser, openConsole, plotPixels, run, startDeployment, waitFor,
} from './harness.mjs';

const LEADER = 257000001;
const VESSEL = 257000002;
const TRAFFIC = 200;
const FIRST_TRAFFIC = 257100000;
// --not-available-fraction 0.1: vessel i is n/a when floor((i + 1) / 10) > floor(i / 10).
const NA_MMSI = FIRST_TRAFFIC + 9;

run('console_ships', 150000, async () => {
  const dep = await startDeployment({
    name: 'ships', runS: 160, traffic: TRAFFIC,
    // Around the formation (the model-scale ships sail from N = E = 0), a 3 km box.
    trafficArgs: ['--area-m', '3000', '--seed', '3'],
  });
  const browser = await launchBrowser();
  const page = await openConsole(browser, dep.url);

  // The follower coordinating, as the page shows it.
  await waitFor('mode COORDINATING in the coordination panel', async () =>
    (await page.getByTestId('mode').textContent()).trim() === 'COORDINATING' || null,
  { timeoutMs: 40000 }).catch((e) => { throw new Error(`${e.message}\n${dep.logs()}`); });

  // Both formation ships drawn, inside the canvas.
  const box = await page.getByTestId('plan').boundingBox();
  const drawn = await waitFor('the leader and the vessel in alongsideConsole.drawn', async () => {
    const d = (await hooks(page)).drawn;
    const l = d.find((v) => v.mmsi === LEADER);
    const v = d.find((x) => x.mmsi === VESSEL);
    return l && v ? { l, v } : null;
  }, { timeoutMs: 20000 });
  for (const s of [drawn.l, drawn.v]) {
    assert.ok(s.x_px >= 0 && s.x_px <= box.width && s.y_px >= 0 && s.y_px <= box.height,
      `ship ${s.mmsi} drawn at (${s.x_px}, ${s.y_px}) outside the ${box.width} x ${box.height} canvas`);
  }
  // 1 m apart at model scale: drawn apart, not on one pixel.
  assert.ok(Math.hypot(drawn.l.x_px - drawn.v.x_px, drawn.l.y_px - drawn.v.y_px) > 2,
    `leader and vessel drawn on top of each other: ${JSON.stringify(drawn)}`);

  // The plots update: more states, and the plots' pixels change as the window slides on.
  const h0 = await hooks(page);
  const err0 = await plotPixels(page, 'error-plot');
  const thr0 = await plotPixels(page, 'thrust-plot');
  assert.ok(err0 && thr0, 'the error and thrust plots have no canvas');
  await waitFor('20 more state events', async () => (await hooks(page)).states >= h0.states + 20,
    { timeoutMs: 10000 });
  await waitFor('the error plot to change', async () =>
    (await plotPixels(page, 'error-plot')) !== err0, { timeoutMs: 10000 });
  await waitFor('the thrust plot to change', async () =>
    (await plotPixels(page, 'thrust-plot')) !== thr0, { timeoutMs: 10000 });
  const h1 = await hooks(page);
  assert.ok(h1.frames > h0.frames, 'no animation frame drawn');
  for (const id of ['err-along', 'err-across', 'err-heading', 'thrust-x', 'thrust-y', 'thrust-z']) {
    const t = (await page.getByTestId(id).textContent()).trim();
    assert.match(t, /-?\d/, `${id} shows no number: ${JSON.stringify(t)}`);
  }

  // The fleet list holds the formation and the traffic.
  let count = '';
  await waitFor(`${TRAFFIC + 2} vessels in the fleet count`, async () => {
    count = (await page.getByTestId('fleet-count').textContent()).trim();
    return Number((count.match(/\d+/) || ['0'])[0]) >= TRAFFIC + 2;
  }, { timeoutMs: 20000 }).catch((e) => {
    throw new Error(`${e.message}; the page shows "${count}"\n${dep.logs()}`);
  });
  // The n/a vessel: heading, SOG, COG shown as n/a.
  await page.getByTestId('fleet-filter').fill(String(NA_MMSI));
  const naRow = page.locator(`[data-testid="fleet-row"][data-mmsi="${NA_MMSI}"]`);
  await naRow.waitFor({ timeout: 10000 });
  const naText = await naRow.innerText();
  assert.ok((naText.match(/n\/a/g) || []).length >= 3,
    `vessel ${NA_MMSI} (heading, SOG and COG not available) shows ${JSON.stringify(naText)}`);
  assert.doesNotMatch(naText, /\b511\b|102\.3/, `raw sentinel shown: ${naText}`);
  await page.getByTestId('fleet-filter').fill('');
  // Nowhere in the visible rows a raw sentinel: SOG never 102.3 kn, COG never 360 deg, HDG
  // never 511 deg (columns: name, MMSI, type, SOG, COG, HDG, age).
  const rows = await waitFor('the fleet rows back once the filter is cleared', async () => {
    const r = await page.getByTestId('fleet-row').allInnerTexts();
    return r.length > 5 ? r : null;
  }, { timeoutMs: 5000 });
  for (const r of rows) {
    const [, , , sog, cog, hdg] = r.split('\t').map((c) => c.trim());
    assert.ok(Number(sog) !== 102.3 && Number(cog) !== 360 && Number(hdg) !== 511,
      `raw sentinel in row ${JSON.stringify(r)}`);
  }

  // Link health has the leader's report stream.
  await page.locator('[data-testid="link-row"][data-topic$="position_report"]').first()
    .waitFor({ timeout: 10000 });

  assert.deepEqual(page.problems, [], 'the page logged errors');
  await figure(page, page, 'console_overview.png');
  await figure(page, page.locator('section.plan-panel'), 'console_plan.png');
  await figure(page, page.locator('section.fleet-panel'), 'console_fleet.png');
  console.log(`states ${h1.states}, frames ${h1.frames}, drawn ${h1.drawn.length} vessels`);
});
