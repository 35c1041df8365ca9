// Browser test (d): commands without the operator token are refused.
//   - the page without a token shows read-only; a command made in it comes back refused (401);
//   - with a wrong token entered the page says the server refused it; the command: 403;
//   - straight to the server: no Authorization 401, a wrong token 403 (commands and
//     acknowledgements), a malformed body with the right token 400 (nothing sent);
//   - a monitor without any token configured says read_only and refuses even a token (403);
//   - meanwhile no StationSetpoint reached the follower: its setpoints_applied, _refused and
//     _rejected and the monitor's station_setpoint count are unchanged, the station is 1 m.

import fs from 'node:fs';
import path from 'node:path';
import {
  assert, binDir, command, launchBrowser, openConsole, profilesFile, Proc, run,
  startDeployment, waitFor,
} from './harness.mjs';

const setpointCounts = (j) => ({
  applied: j.follower.setpoints_applied,
  refused: j.follower.setpoints_refused,
  rejected: j.follower.setpoints_rejected,
  seen_by_monitor: j.topics && j.topics.station_setpoint ? j.topics.station_setpoint.received : null,
  distance_m: j.follower.reference.distance_m,
});

async function post(url, pathname, body, token) {
  const headers = { 'Content-Type': 'application/json' };
  if (token !== undefined) headers.Authorization = `Bearer ${token}`;
  const res = await fetch(new URL(pathname, url), {
    method: 'POST', headers, body: typeof body === 'string' ? body : JSON.stringify(body),
  });
  return { status: res.status, body: await res.text() };
}

run('console_readonly', 110000, async () => {
  const dep = await startDeployment({ name: 'readonly', runS: 120 });
  const first = await dep.stream.waitFor('a status line with the follower', (j) =>
    j.follower && j.follower.mode === 'coordinating', { timeoutMs: 40000 })
    .catch((e) => { throw new Error(`${e.message}\n${dep.logs()}`); });
  const counts0 = setpointCounts(first);

  const browser = await launchBrowser();
  const page = await openConsole(browser, dep.url);
  // Read-only without a token.
  const banner = page.getByTestId('read-only-banner');
  assert.ok(await banner.isVisible(), 'no read-only banner without a token');
  assert.match(await banner.textContent(), /read-only/i);

  // A command from the page without a token: refused, 401.
  await page.getByTestId('cmd-distance').fill('3');
  const r1 = await command(page, 'cmd-set-station');
  assert.match(r1, /refused \(401\)/, `set station without a token: ${r1}`);
  const r2 = await command(page, 'cmd-break-away');
  assert.match(r2, /refused \(401\)/, `break away without a token: ${r2}`);
  assert.ok(await banner.isVisible(), 'the banner went without a token');

  // A wrong token entered in the page: 403, and the page says so.
  await page.getByTestId('token-input').fill('not-the-operator-token-0000');
  await page.getByTestId('token-save').click();
  const r3 = await command(page, 'cmd-set-station');
  assert.match(r3, /refused \(403\)/, `set station with a wrong token: ${r3}`);
  await waitFor('the banner to say the token was refused', async () =>
    (await banner.isVisible()) && /refused/i.test(await banner.textContent()));

  // Straight to the server.
  const cmd = { command: 'set_station', distance_m: 3, bearing_rad: 1.5708, heading_offset_rad: 0, confirm: true };
  assert.equal((await post(dep.url, '/api/command', cmd)).status, 401, 'no token');
  assert.equal((await post(dep.url, '/api/command', cmd, 'wrong-token-wrong-token')).status, 403, 'wrong token');
  assert.equal((await post(dep.url, '/api/command', { command: 'approach', confirm: true }, '')).status, 401, 'empty token');
  assert.equal((await post(dep.url, '/api/alarms/ack', { id: 'report_gap' })).status, 401, 'ack, no token');
  assert.equal((await post(dep.url, '/api/alarms/ack', { id: 'report_gap' }, 'wrong-token-wrong-token')).status, 403, 'ack, wrong token');
  // The right token but no confirmation, or a malformed body: 400, nothing sent.
  assert.equal((await post(dep.url, '/api/command', { ...cmd, confirm: false }, dep.token)).status, 400, 'no confirm');
  assert.equal((await post(dep.url, '/api/command', '{"command": "set_station", ', dep.token)).status, 400, 'malformed');
  // Reading stays open.
  const state = await fetch(new URL('/api/state', dep.url));
  assert.equal(state.status, 200);

  // A second monitor on the same fleet without any token: read-only, refuses every token.
  const dir = path.join(dep.dir, 'monitor2');
  fs.mkdirSync(dir, { recursive: true });
  const urlFile = path.join(dir, 'monitor.url');
  const m2 = new Proc('monitor2', [
    path.join(binDir(), 'monitor', 'alongside-monitor'), '--config', 't3.3',
    '--domain', String(dep.domain), '--profiles', profilesFile(), '--time-scale', String(dep.timeScale),
    '--duration-s', '600', '--display', 'off', '--http', 'on', '--http-port', '0',
    '--http-url-file', urlFile,
  ], dep.dir);
  try {
    const url2 = await waitFor('the second monitor\'s URL', () => {
      try {
        const t = fs.readFileSync(urlFile, 'utf8');
        return t.endsWith('\n') ? t.trim() : null;
      } catch {
        return null;
      }
    }, { timeoutMs: 20000, intervalMs: 50 });
    const hello = await (await fetch(new URL('/api/hello', url2))).json();
    assert.equal(hello.read_only, true, `hello of a monitor without a token: ${JSON.stringify(hello)}`);
    assert.equal((await post(url2, '/api/command', cmd, dep.token)).status, 403, 'read-only monitor');
    const page2 = await openConsole(browser, url2);
    assert.match(await page2.getByTestId('read-only-banner').textContent(), /no operator token configured/i);
  } finally {
    await m2.stop();
  }

  // Nothing reached the follower: 10 more status lines (5 wall s, 50 scenario s) later every
  // setpoint count is what it was, and the station is the deployment's 1 m.
  const from = dep.stream.poll().lines.length;
  const later = await dep.stream.waitFor('10 more status lines', () => true, { from: from + 10 });
  assert.deepEqual(setpointCounts(later), counts0, 'a StationSetpoint reached the follower');
  assert.equal(counts0.distance_m, 1.0);
  assert.equal(later.follower.mode, 'coordinating');
});
