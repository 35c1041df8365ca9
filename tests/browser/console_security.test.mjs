// Browser test (issue 9): the console shows the monitor's DDS Security, and operator login is
// tied to the operator role.
//   - an insecure fleet (ALONGSIDE_INSECURE=1, as every browser test runs): a red banner "INSECURE
//     — DDS Security is off: ..." at the top of the page, with nothing to dismiss it (Escape and
//     clicks leave it), and the header's indicator says INSECURE;
//   - a secured monitor (a fresh dev-fleet PKI, ALONGSIDE_INSECURE unset for it) running as the
//     identity `observer` with the operator token configured: no banner, the indicator "secured
//     · observer (observer)", the page read-only with the role as the reason, a login with the
//     right token refused (403) naming the role, a command too; the refusals in its audit log;
//   - the same PKI's `monitor` identity (role operator): no banner, "secured · monitor
//     (operator)", and the login accepted.

import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import {
  assert, binDir, claimDomain, command, launchBrowser, onCleanup, openConsole, Proc,
  profilesFile, run, screenshot, startDeployment, waitFor, waitForUrl,
} from './harness.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const makePki = path.resolve(here, '../../deploy/security/make-pki.sh');
const ROLE_REASON = "this monitor's identity 'observer' has role observer, not operator";
const escape = (s) => s.replace(/[.*+?^${}()|[\]\\]/g, '\\$&');

/** A secured monitor alone on `domain` (the child's environment without ALONGSIDE_INSECURE). */
async function securedMonitor(dep, name, domain, pki, identity) {
  const dir = path.join(dep.dir, name);
  fs.mkdirSync(dir, { recursive: true });
  const urlFile = path.join(dir, 'monitor.url');
  const audit = path.join(dir, 'monitor.audit.jsonl');
  const env = { ...process.env };
  delete env.ALONGSIDE_INSECURE;
  const proc = new Proc(name, [
    path.join(binDir(), 'monitor', 'alongside-monitor'), '--config', 't3.3',
    '--domain', String(domain), '--profiles', profilesFile(), '--time-scale', '10',
    '--duration-s', '1500', '--display', 'off', '--http', 'on', '--http-port', '0',
    '--http-url-file', urlFile, '--operator-token-file', path.join(dep.dir, 'operator.token'),
    '--security-dir', pki, '--identity', identity, '--audit-log', audit,
  ], dep.dir, { env });
  onCleanup(() => proc.stop());
  const url = await waitForUrl(proc, urlFile);
  return { proc, url, audit };
}

async function post(url, pathname, body, token) {
  const headers = { 'Content-Type': 'application/json' };
  if (token !== undefined) headers.Authorization = `Bearer ${token}`;
  const res = await fetch(new URL(pathname, url), { method: 'POST', headers, body: JSON.stringify(body) });
  return { status: res.status, json: await res.json().catch(() => null) };
}

const auditEvents = (file) => {
  try {
    return fs.readFileSync(file, 'utf8').split('\n').filter((l) => l.trim()).map((l) => JSON.parse(l));
  } catch {
    return [];
  }
};

run('console_security', 150000, async () => {
  const dep = await startDeployment({ name: 'security', runS: 150 });
  const browser = await launchBrowser();

  // ---- insecure fleet: the red banner, not dismissable ------------------------------------
  const hello = await (await fetch(new URL('/api/hello', dep.url))).json();
  assert.equal(hello.security && hello.security.mode, 'insecure', JSON.stringify(hello.security));
  const page = await openConsole(browser, dep.url);
  const banner = page.getByTestId('security-banner');
  await waitFor('the red insecure banner', () => banner.isVisible(), { timeoutMs: 10000 });
  const text = (await banner.textContent()).trim();
  assert.equal(
    text,
    'INSECURE \u2014 DDS Security is off: anyone on the network can read, pose as a ship or command one',
  );
  const look = await banner.evaluate((el) => {
    const cs = getComputedStyle(el);
    const box = el.getBoundingClientRect();
    return { bg: cs.backgroundColor, color: cs.color, top: box.top, height: box.height,
      buttons: el.querySelectorAll('button, [role="button"], a').length };
  });
  const [r, g, b] = look.bg.match(/\d+/g).map(Number);
  assert.ok(r >= 150 && g <= 60 && b <= 80, `banner background not red: ${look.bg}`);
  assert.ok(look.top < 120 && look.height > 10, `banner not at the top: ${JSON.stringify(look)}`);
  assert.equal(look.buttons, 0, 'the insecure banner has something to dismiss it');
  await banner.click();
  await page.keyboard.press('Escape');
  assert.ok(await banner.isVisible(), 'the insecure banner went after a click and Escape');
  const status = page.getByTestId('security-status');
  assert.equal(await status.getAttribute('data-mode'), 'insecure');
  assert.match(await status.textContent(), /INSECURE/);
  await screenshot(page.locator('body'), 'console_insecure.png');

  // ---- a secured monitor as `observer`: read-only, login refused naming the role ----------
  const pki = path.join(dep.dir, 'pki');
  execFileSync('bash', [makePki, 'dev-fleet', pki], { stdio: ['ignore', 'ignore', 'inherit'] });
  const domain = await claimDomain();
  const obs = await securedMonitor(dep, 'monitor-observer', domain, pki, 'observer');
  const h2 = await (await fetch(new URL('/api/hello', obs.url))).json();
  assert.equal(h2.security.mode, 'secured');
  assert.equal(h2.security.identity, 'observer');
  assert.equal(h2.security.role, 'observer');
  assert.equal(h2.read_only, true);
  assert.equal(h2.read_only_reason, ROLE_REASON);
  assert.match(obs.proc.text(), new RegExp(`console read-only: ${escape(ROLE_REASON)}`));

  const page2 = await openConsole(browser, obs.url);
  assert.equal(await page2.getByTestId('security-banner').isVisible(), false,
    'the insecure banner shows on a secured monitor');
  const status2 = page2.getByTestId('security-status');
  assert.equal(await status2.getAttribute('data-mode'), 'secured');
  assert.equal((await status2.textContent()).trim(), 'secured \u00b7 observer (observer)');
  const ro = page2.getByTestId('read-only-banner');
  assert.ok(await ro.isVisible(), 'no read-only banner on an observer monitor');
  assert.match(await ro.textContent(), new RegExp(`Read-only: ${escape(ROLE_REASON)}`));
  // The right token: the login is refused, naming the role.
  await page2.getByTestId('token-input').fill(dep.token);
  await page2.getByTestId('token-save').click();
  const login = await waitFor('the login result', async () => {
    const t = (await page2.getByTestId('login-result').textContent()).trim();
    return /refused|logged in/.test(t) ? t : null;
  }, { timeoutMs: 10000 });
  assert.match(login, new RegExp(`login refused \\(403\\): .*${escape(ROLE_REASON)}`));
  assert.ok(await ro.isVisible(), 'the read-only banner went after a refused login');
  await page2.getByTestId('cmd-distance').fill('3');
  const r1 = await command(page2, 'cmd-set-station');
  assert.match(r1, new RegExp(`refused \\(403\\): .*${escape(ROLE_REASON)}`), r1);
  // Straight to the server: the same.
  const direct = await post(obs.url, '/api/login', {}, dep.token);
  assert.equal(direct.status, 403);
  assert.match(direct.json.error, new RegExp(escape(ROLE_REASON)));
  await screenshot(page2.locator('body'), 'console_observer.png');
  // The audit log: both logins and the command, refused, with their origin.
  const events = await waitFor('the refusals in the audit log', () => {
    const e = auditEvents(obs.audit);
    return e.length >= 3 ? e : null;
  }, { timeoutMs: 5000 });
  const kinds = events.map((e) => `${e.event}:${e.reason}`);
  assert.deepEqual(kinds.filter((k) => k === 'operator_login_refused:read_only').length, 2, kinds.join(' '));
  assert.ok(kinds.includes('operator_command_refused:read_only'), kinds.join(' '));
  for (const e of events) {
    assert.equal(e.identity, 'observer');
    assert.match(e.origin, /^console client=127\.0\.0\.1:\d+ login=/);
  }

  // ---- the same PKI's operator identity: login accepted ------------------------------------
  const op = await securedMonitor(dep, 'monitor-operator', domain, pki, 'monitor');
  const h3 = await (await fetch(new URL('/api/hello', op.url))).json();
  assert.equal(h3.read_only, false, JSON.stringify(h3));
  assert.equal(h3.security.role, 'operator');
  const page3 = await openConsole(browser, op.url);
  assert.equal(await page3.getByTestId('security-banner').isVisible(), false);
  assert.equal((await page3.getByTestId('security-status').textContent()).trim(),
    'secured \u00b7 monitor (operator)');
  await page3.getByTestId('token-input').fill(dep.token);
  await page3.getByTestId('token-save').click();
  const ok = await waitFor('the login result', async () => {
    const t = (await page3.getByTestId('login-result').textContent()).trim();
    return /refused|logged in/.test(t) ? t : null;
  }, { timeoutMs: 10000 });
  assert.match(ok, /^logged in/);
  assert.equal(await page3.getByTestId('read-only-banner').isVisible(), false);
  const opEvents = await waitFor('the login in the audit log', () => {
    const e = auditEvents(op.audit).filter((x) => x.event === 'operator_login');
    return e.length ? e : null;
  }, { timeoutMs: 5000 });
  assert.equal(opEvents[0].identity, 'monitor');
});
