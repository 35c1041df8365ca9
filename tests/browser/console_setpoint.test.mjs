// Browser test (c): operator commands made in the page move the follower, as its own status
// says. With the token entered in the page:
//   1. set station 2 m abeam to starboard (from 1 m): CoordinationStatus reference distance
//      2 m, setpoints_applied + 1, and the formation converges there: the monitor's measured
//      separation within 5 cm of 2 m and its along/across errors under 5 cm, for 10 scenario s;
//   2. break away: broken_away, the break-away station (5 m), separation within 10 cm of it;
//   3. approach: back to the kept 2 m station, converged as in 1;
//   4. switch scheme to the virtual vehicle and back: the follower runs it, coordinating, the
//      ships apart; back on the observer-controller it converges on the 2 m station again.
// Everything is asserted from the monitor's JSON Lines stream: `follower` (the follower's
// CoordinationStatus) and `formation` (the monitor's own measurement).

import {
  assert, command, enterToken, launchBrowser, openConsole, run, startDeployment, waitFor,
} from './harness.mjs';

const BREAK_AWAY_M = 5;  // the deployment's --break-away-distance-m

/**
 * Waits until `n` consecutive status lines satisfy pred: a condition that holds (20 lines: 10
 * scenario s at the harness's 0.5 s status period), not a blip.
 */
async function held(stream, what, pred, { n = 20, timeoutMs = 60000 } = {}) {
  let run = 0;
  let i = stream.poll().lines.length;
  return waitFor(what, () => {
    stream.poll();
    for (; i < stream.lines.length; ++i) {
      run = pred(stream.lines[i]) ? run + 1 : 0;
      if (run >= n) return stream.lines[i];
    }
    return null;
  }, { timeoutMs, intervalMs: 100 }).catch((e) => {
    const l = stream.latest();
    throw new Error(`${e.message}\nnewest: follower ${JSON.stringify(l && l.follower)}\n` +
      `formation ${JSON.stringify(l && l.formation)}`);
  });
}

const near = (a, b, tol) => typeof a === 'number' && Math.abs(a - b) <= tol;
const converged = (d) => (j) => j.follower && j.formation &&
  j.follower.mode === 'coordinating' && near(j.follower.reference.distance_m, d, 1e-9) &&
  near(j.formation.separation_m, d, 0.05) &&
  Math.abs(j.formation.along_m) < 0.05 && Math.abs(j.formation.across_m) < 0.05;

run('console_setpoint', 230000, async () => {
  const dep = await startDeployment({ name: 'setpoint', runS: 240 });
  const browser = await launchBrowser();
  const page = await openConsole(browser, dep.url);
  await enterToken(page, dep.token);

  // Settled on the deployment's station, 1 m abeam.
  const before = await held(dep.stream, 'the formation settled at 1 m', converged(1.0),
    { timeoutMs: 60000 }).catch((e) => { throw new Error(`${e.message}\n${dep.logs()}`); });
  const applied0 = before.follower.setpoints_applied;

  // 1. Set station: 2 m at bearing 90 deg, heading offset 0.
  await page.getByTestId('cmd-distance').fill('2');
  await page.getByTestId('cmd-bearing-deg').fill('90');
  await page.getByTestId('cmd-heading-offset-deg').fill('0');
  const r1 = await command(page, 'cmd-set-station');
  assert.match(r1, /^accepted #\d+/, `set station: ${r1}`);
  const t1 = Date.now();
  const got = await dep.stream.waitFor('the follower to report the 2 m station', (j) =>
    j.follower && near(j.follower.reference.distance_m, 2.0, 1e-9), { timeoutMs: 10000 });
  assert.equal(got.follower.setpoints_applied, applied0 + 1, 'setpoints_applied');
  assert.ok(near(got.follower.reference.bearing_rad, Math.PI / 2, 1e-6),
    `bearing ${got.follower.reference.bearing_rad}`);
  const at2 = await held(dep.stream, 'the formation converged at 2 m', converged(2.0));
  console.log(`2 m station held ${((Date.now() - t1) / 1000).toFixed(1)} wall s after the ` +
    `command: separation ${at2.formation.separation_m.toFixed(3)} m, along ` +
    `${(at2.formation.along_m * 1e3).toFixed(1)} mm, across ${(at2.formation.across_m * 1e3).toFixed(1)} mm`);

  // 2. Break away.
  const r2 = await command(page, 'cmd-break-away');
  assert.match(r2, /^accepted #\d+/, `break away: ${r2}`);
  const away = await held(dep.stream, `broken away to ${BREAK_AWAY_M} m`, (j) =>
    j.follower && j.follower.broken_away === true &&
    near(j.follower.reference.distance_m, BREAK_AWAY_M, 1e-6) &&
    j.formation && near(j.formation.separation_m, BREAK_AWAY_M, 0.1));
  console.log(`broken away: separation ${away.formation.separation_m.toFixed(3)} m`);

  // 3. Approach: back to the kept station.
  const r3 = await command(page, 'cmd-approach');
  assert.match(r3, /^accepted #\d+/, `approach: ${r3}`);
  const back = await held(dep.stream, 'back at the kept 2 m station', (j) =>
    j.follower && j.follower.broken_away === false && converged(2.0)(j));
  console.log(`approached: separation ${back.formation.separation_m.toFixed(3)} m`);
  assert.equal(back.follower.setpoints_applied, applied0 + 3, 'three setpoints applied');

  // 4. Switch scheme to the virtual vehicle (bumpless): the follower runs it, coordinating, and
  //    the ships stay well apart (no step towards the leader) for 10 scenario s; then back to
  //    the observer-controller, which converges on the 2 m station again.
  await page.getByTestId('cmd-scheme').selectOption('virtual_vehicle');
  const r4 = await command(page, 'cmd-switch-scheme');
  assert.match(r4, /^accepted #\d+/, `switch scheme: ${r4}`);
  let minSeparation = Infinity;
  const vv = await held(dep.stream, 'the virtual vehicle running, the ships apart', (j) => {
    if (!(j.follower && j.follower.scheme === 'virtual_vehicle')) return false;
    minSeparation = Math.min(minSeparation, j.formation ? j.formation.separation_m : Infinity);
    return j.follower.mode === 'coordinating' && j.formation && j.formation.separation_m > 1.5;
  });
  await waitFor('the page to show the virtual-vehicle scheme', async () =>
    /virtual/i.test(await page.getByTestId('scheme').textContent()));
  console.log(`virtual vehicle: separation ${vv.formation.separation_m.toFixed(3)} m, ` +
    `position error ${vv.formation.position_error_m.toFixed(3)} m, min separation ` +
    `${minSeparation.toFixed(3)} m`);
  await page.getByTestId('cmd-scheme').selectOption('observer_controller');
  const r5 = await command(page, 'cmd-switch-scheme');
  assert.match(r5, /^accepted #\d+/, `switch scheme back: ${r5}`);
  const oc = await held(dep.stream, 'the observer-controller back on the 2 m station', (j) =>
    j.follower && j.follower.scheme === 'observer_controller' && converged(2.0)(j));
  assert.equal(oc.follower.setpoints_applied, applied0 + 5, 'five setpoints applied');
  assert.equal(oc.follower.setpoints_rejected, before.follower.setpoints_rejected,
    'a setpoint was rejected at the follower');
  assert.deepEqual(page.problems, [], 'the page logged errors');
});
