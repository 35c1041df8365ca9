// Browser test (b): the leader process is killed (SIGKILL) under a running deployment; the
// console raises the stale-leader alarm (report_gap) and, once the follower declares SAFE, the
// follower_safe alarm, each once (no re-alarm storm while the leader stays dead); the operator
// acknowledges report_gap in the page and a second console, opened without a token, shows it
// acknowledged too (acknowledgement shared by every console). Screenshot: console_alarm.png.

import {
  assert, enterToken, launchBrowser, openConsole, run, screenshot, startDeployment, waitFor,
} from './harness.mjs';

const alarmSel = (kind) => `[data-testid="alarm"][data-kind="${kind}"]`;

run('console_alarm', 110000, async () => {
  const dep = await startDeployment({ name: 'alarm', runS: 120 });
  const browser = await launchBrowser();
  const page = await openConsole(browser, dep.url);
  await enterToken(page, dep.token);
  await waitFor('mode COORDINATING', async () =>
    (await page.getByTestId('mode').textContent()).trim() === 'COORDINATING' || null,
  { timeoutMs: 40000 }).catch((e) => { throw new Error(`${e.message}\n${dep.logs()}`); });
  // Settled: no stale-leader or SAFE alarm active before the kill.
  for (const kind of ['report_gap', 'follower_safe']) {
    assert.equal(await page.locator(`${alarmSel(kind)}[data-active="true"]`).count(), 0,
      `${kind} active before the leader was killed`);
  }

  const killedAt = Date.now();
  dep.procs.leader.kill('SIGKILL');
  await dep.procs.leader.exit;

  // Stale leader: report age > --stale-after-s (1 scenario s = 0.1 wall s at time scale 10).
  await page.locator(`${alarmSel('report_gap')}[data-active="true"]`)
    .waitFor({ timeout: 10000 });
  const gapS = (Date.now() - killedAt) / 1000;
  // SAFE after --safe-after-s 3 (0.3 wall s) without reports.
  await page.locator(`${alarmSel('follower_safe')}[data-active="true"]`)
    .waitFor({ timeout: 15000 });
  const safeS = (Date.now() - killedAt) / 1000;
  await waitFor('mode SAFE in the coordination panel', async () =>
    (await page.getByTestId('mode').textContent()).trim() === 'SAFE' || null, { timeoutMs: 10000 });
  console.log(`report_gap shown ${gapS.toFixed(2)} s, follower_safe ${safeS.toFixed(2)} s after the kill`);

  const gap = page.locator(alarmSel('report_gap'));
  assert.equal(await gap.getAttribute('data-acked'), 'false');
  await screenshot(page, 'console_alarm.png');

  // Acknowledge in the page.
  await gap.getByTestId('alarm-ack').click();
  await waitFor('report_gap acknowledged in this console', async () =>
    (await gap.getAttribute('data-acked')) === 'true', { timeoutMs: 10000 });
  assert.equal(await gap.getAttribute('data-active'), 'true', 'still active: the leader is dead');

  // A second console, without a token, sees the acknowledgement.
  const other = await openConsole(browser, dep.url);
  await waitFor('report_gap acknowledged in a second console', async () =>
    (await other.locator(alarmSel('report_gap')).getAttribute('data-acked')) === 'true',
  { timeoutMs: 10000 });

  // No re-alarm storm: while the leader stays dead (watched over 10 more status lines, 5 wall
  // s), each alarm is listed once and the acknowledgement stays.
  const from = dep.stream.poll().lines.length;
  await dep.stream.waitFor('10 more status lines', (_, i) => true, { from: from + 10 });
  for (const kind of ['report_gap', 'follower_safe']) {
    assert.equal(await page.locator(alarmSel(kind)).count(), 1, `${kind} listed more than once`);
  }
  assert.equal(await gap.getAttribute('data-acked'), 'true', 'the acknowledgement did not stay');
  // The monitor's own stream agrees.
  const last = dep.stream.latest();
  const kinds = (last.alarms || []).map((a) => a.kind);
  assert.ok(kinds.includes('report_gap') && kinds.includes('follower_safe'),
    `alarms in the status stream: ${JSON.stringify(last.alarms)}`);
  assert.deepEqual(page.problems, [], 'the page logged errors');
  assert.deepEqual(other.problems, [], 'the second page logged errors');
});
