// The browser tests' harness (docs/console.md, "Browser tests and load"):
// a real deployment (alongside-leader, -vessel, -follower, -monitor, optionally -traffic) on a
// claimed DDS domain and one scaled clock, headless Debian chromium driven by playwright-core,
// waits on conditions with deadlines, and clean-up that runs however the test ends.
//
// Environment (set by CTest, tests/browser/CMakeLists.txt):
//   ALONGSIDE_BIN_DIR         build/services: <kind>/alongside-<kind>
//   ALONGSIDE_PROFILES_FILE   the Fast DDS profiles file of the fleet
//   ALONGSIDE_NODE_MODULES    directory holding node_modules/playwright-core (npm ci, build tree)
//   ALONGSIDE_CHROMIUM        the browser (default /usr/bin/chromium); absent: exit 77 (skip)
//   ALONGSIDE_BROWSER_OUT     where runs (logs, status streams) and figures go
//
// Exit codes of a test script: 0 passed, 1 failed, 77 skipped (no chromium).

import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { randomBytes } from 'node:crypto';
import fs from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';

export const SKIP = 77;

const env = (name, fallback) => {
  const v = process.env[name];
  if (v !== undefined && v !== '') return v;
  if (fallback !== undefined) return fallback;
  throw new Error(`environment variable ${name} is not set (run the test through ctest)`);
};

export const binDir = () => env('ALONGSIDE_BIN_DIR');
export const profilesFile = () => env('ALONGSIDE_PROFILES_FILE');
export const outDir = () => env('ALONGSIDE_BROWSER_OUT');
export const chromiumPath = () => env('ALONGSIDE_CHROMIUM', '/usr/bin/chromium');
export const figuresDir = () => path.join(outDir(), 'figures');

export const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

// ---- clean-up, whatever happens ------------------------------------------------------------

const cleanups = [];
const children = new Set();

/** Registers an async clean-up step; run in reverse order at the end of run(). */
export function onCleanup(fn) {
  cleanups.push(fn);
}

async function runCleanups() {
  while (cleanups.length > 0) {
    const fn = cleanups.pop();
    try {
      await fn();
    } catch (e) {
      console.error(`clean-up step failed: ${e && e.stack ? e.stack : e}`);
    }
  }
}

// Last resort (the script is exiting, e.g. on an uncaught error): SIGKILL what is left.
process.on('exit', () => {
  for (const c of children) {
    try {
      c.kill('SIGKILL');
    } catch {
      /* already gone */
    }
  }
});

/**
 * Runs a test body: prints PASS / FAIL, runs every clean-up step (also on failure, SIGINT,
 * SIGTERM or a deadline of its own), and exits 0, 1 (or an error's own exitCode) or 77.
 * @param {string} name
 * @param {number} deadlineMs the test's own deadline (below CTest's TIMEOUT, so that clean-up runs)
 * @param {() => Promise<void>} body
 */
export function run(name, deadlineMs, body) {
  let finished = false;
  const finish = async (code, message) => {
    if (finished) return;
    finished = true;
    if (message) console.error(message);
    await runCleanups();
    console.log(`${code === 0 ? 'PASS' : code === SKIP ? 'SKIP' : 'FAIL'} ${name}`);
    process.exit(code);
  };
  for (const sig of ['SIGINT', 'SIGTERM']) {
    process.on(sig, () => finish(1, `${name}: ${sig} received, cleaning up`));
  }
  const timer = setTimeout(
    () => finish(1, `${name}: the test's own deadline of ${deadlineMs / 1000} s passed`),
    deadlineMs,
  );
  timer.unref();
  (async () => {
    if (!fs.existsSync(chromiumPath())) {
      await finish(SKIP, `${name}: skipped: no chromium at ${chromiumPath()}`);
      return;
    }
    try {
      await body();
      await finish(0);
    } catch (e) {
      await finish(e && Number.isInteger(e.exitCode) ? e.exitCode : 1, `${name}: ${e && e.stack ? e.stack : e}`);
    }
  })();
}

// ---- waiting on conditions ---------------------------------------------------------------

/**
 * Polls `probe` until it returns a truthy value, or throws after `timeoutMs` naming `what` and
 * the last value seen.
 */
export async function waitFor(what, probe, { timeoutMs = 30000, intervalMs = 200 } = {}) {
  const end = Date.now() + timeoutMs;
  let last;
  for (;;) {
    try {
      last = await probe();
      if (last) return last;
    } catch (e) {
      last = `probe threw: ${e && e.message ? e.message : e}`;
    }
    if (Date.now() > end) {
      const shown = typeof last === 'string' ? last : JSON.stringify(last);
      throw new Error(`timed out after ${timeoutMs / 1000} s waiting for ${what}; last: ${shown}`);
    }
    await sleep(intervalMs);
  }
}

// ---- a DDS domain nobody else on this host holds -----------------------------------------

/**
 * Claims a DDS domain the way tests/common/test_domain.h does: an exclusive flock on
 * <tmp>/alongside-test-domains/<id>.lock, held by a flock(1) child for as long as this script
 * runs (the lock goes when the child does, however this script ends).
 */
export async function claimDomain() {
  const dir = path.join(process.env.TMPDIR || '/tmp', 'alongside-test-domains');
  fs.mkdirSync(dir, { recursive: true });
  const first = 10;
  const last = 229;
  const span = last - first + 1;
  const start = process.pid % span;
  for (let i = 0; i < span; ++i) {
    const domain = first + ((start + i) % span);
    const file = path.join(dir, `${domain}.lock`);
    const holder = spawn('flock', ['-n', '-E', '75', file, '-c', 'echo locked; exec cat'], {
      stdio: ['pipe', 'pipe', 'inherit'],
    });
    const got = await new Promise((resolve) => {
      holder.stdout.once('data', () => resolve(true));
      holder.once('exit', () => resolve(false));
      holder.once('error', () => resolve(false));
    });
    if (got) {
      children.add(holder);
      onCleanup(() => {
        holder.stdin.end();
        children.delete(holder);
      });
      return domain;
    }
  }
  throw new Error(`no free DDS domain in ${dir}`);
}

// ---- processes -----------------------------------------------------------------------------

export class Proc {
  /**
   * Starts `argv` with stdout and stderr in <dir>/<name>.log.
   * @param {object} [o]
   * @param {object} [o.env] the child's environment (default: this script's)
   */
  constructor(name, argv, dir, { env } = {}) {
    this.name = name;
    this.argv = argv;
    this.log = path.join(dir, `${name}.log`);
    const fd = fs.openSync(this.log, 'w');
    this.child = spawn(argv[0], argv.slice(1), { stdio: ['ignore', fd, fd], env: env ?? process.env });
    fs.closeSync(fd);
    children.add(this.child);
    this.exit = new Promise((resolve) => {
      this.child.once('exit', (code, signal) => {
        children.delete(this.child);
        this.code = code;
        this.signal = signal;
        resolve({ code, signal });
      });
      this.child.once('error', (e) => {
        children.delete(this.child);
        this.code = -1;
        resolve({ code: -1, signal: null, error: e });
      });
    });
  }

  get pid() {
    return this.child.pid;
  }

  get running() {
    return this.code === undefined;
  }

  kill(signal) {
    if (this.running) this.child.kill(signal);
  }

  /** SIGTERM, then SIGKILL after timeoutMs; resolves to the exit. */
  async stop(timeoutMs = 10000) {
    if (!this.running) return { code: this.code, signal: this.signal };
    this.child.kill('SIGTERM');
    const timer = setTimeout(() => this.kill('SIGKILL'), timeoutMs);
    const r = await this.exit;
    clearTimeout(timer);
    return r;
  }

  text() {
    try {
      return fs.readFileSync(this.log, 'utf8');
    } catch {
      return '';
    }
  }

  tail(lines = 25) {
    return this.text().split('\n').slice(-lines).join('\n');
  }
}

/** Resolves to the URL a process wrote to `urlFile` (whole, newline-terminated). */
export async function waitForUrl(proc, urlFile, timeoutMs = 20000) {
  return waitFor(
    `${proc.name} to write its console URL`,
    () => {
      if (!proc.running) throw new Error(`${proc.name} exited (code ${proc.code}):\n${proc.tail()}`);
      try {
        const text = fs.readFileSync(urlFile, 'utf8');
        return text.endsWith('\n') ? text.trim() : null;
      } catch {
        return null;
      }
    },
    { timeoutMs, intervalMs: 50 },
  );
}

/** A fresh directory for one run under ALONGSIDE_BROWSER_OUT/runs. */
export function scratch(name) {
  const dir = path.join(outDir(), 'runs', name);
  fs.rmSync(dir, { recursive: true, force: true });
  fs.mkdirSync(dir, { recursive: true });
  return dir;
}

// ---- the monitor's JSON Lines stream -------------------------------------------------------

export class StatusStream {
  constructor(file) {
    this.file = file;
    this.offset = 0;
    this.lines = [];
    this.final = null;
  }

  poll() {
    let buf;
    try {
      buf = fs.readFileSync(this.file);
    } catch {
      return this;
    }
    const chunk = buf.subarray(this.offset).toString('utf8');
    const nl = chunk.lastIndexOf('\n');
    if (nl < 0) return this;
    this.offset += Buffer.byteLength(chunk.slice(0, nl + 1), 'utf8');
    for (const line of chunk.slice(0, nl).split('\n')) {
      if (!line.trim()) continue;
      const j = JSON.parse(line);
      if (j.type === 'final') this.final = j;
      else this.lines.push(j);
    }
    return this;
  }

  latest() {
    this.poll();
    return this.lines.length ? this.lines[this.lines.length - 1] : null;
  }

  /** The first line from index `from` on satisfying pred, waiting up to timeoutMs. */
  async waitFor(what, pred, { timeoutMs = 30000, from = 0 } = {}) {
    let i = from;
    return waitFor(
      what,
      () => {
        this.poll();
        for (; i < this.lines.length; ++i) {
          if (pred(this.lines[i])) return this.lines[i];
        }
        return null;
      },
      { timeoutMs, intervalMs: 100 },
    ).catch((e) => {
      const l = this.latest();
      throw new Error(`${e.message}\nnewest status line: ${l ? JSON.stringify(l) : 'none'}`);
    });
  }
}

// ---- a deployment --------------------------------------------------------------------------

/**
 * Starts the UNREP deployment (deploy/fleets/unrep.pbtxt's processes and options, scenario
 * t3.3, time scale 10) with the monitor serving the console on an ephemeral port, and registers
 * its stop. Resolves once the monitor has written its URL.
 * @param {object} o
 * @param {string} o.name            run name (directory under runs/)
 * @param {number} [o.runS]          how long the processes run by themselves, wall s (the
 *                                   bound if this script dies without cleaning up)
 * @param {boolean} [o.token]        give the monitor an operator token file (default true)
 * @param {number} [o.traffic]       also start alongside-traffic with this many vessels
 * @param {string[]} [o.trafficArgs] more alongside-traffic options
 * @param {string[]} [o.monitorArgs] more monitor options
 */
export async function startDeployment(o) {
  const timeScale = o.timeScale ?? 10;
  const runS = o.runS ?? 300;
  const dir = scratch(o.name);
  const domain = await claimDomain();
  const epochNs = BigInt(Date.now() + 3000) * 1000000n;
  const durationS = String(runS * timeScale);
  const common = [
    '--domain', String(domain), '--profiles', profilesFile(), '--time-scale', String(timeScale),
    '--epoch-unix-ns', epochNs.toString(), '--duration-s', durationS,
  ];
  const bin = (kind) => path.join(binDir(), kind, `alongside-${kind}`);
  const scenario = ['--config', o.scenario ?? 't3.3'];
  const token = o.token === false ? null : randomBytes(16).toString('hex');
  const tokenFile = path.join(dir, 'operator.token');
  if (token) fs.writeFileSync(tokenFile, `${token}\n`, { mode: 0o600 });
  const urlFile = path.join(dir, 'monitor.url');
  const statusFile = path.join(dir, 'monitor.jsonl');

  const procs = {};
  const start = (name, argv) => {
    procs[name] = new Proc(name, argv, dir);
    return procs[name];
  };
  onCleanup(async () => {
    // Reverse start order, like the fleet launcher; each gets SIGTERM, then SIGKILL.
    const results = await Promise.all(
      Object.values(procs).reverse().map(async (p) => [p.name, await p.stop(10000)]),
    );
    for (const [name, r] of results) {
      if (r.code !== 0 && !(name === 'leader' && r.signal === 'SIGKILL')) {
        console.error(`${name} ended with code ${r.code} signal ${r.signal}; log ${procs[name].log}:`);
        console.error(procs[name].tail(15));
      }
    }
  });

  start('monitor', [
    bin('monitor'), ...scenario, ...common,
    '--status-out', statusFile, '--status-period-s', String(o.statusPeriodS ?? 0.5),
    '--display', 'off', '--min-separation-m', '0.5',
    '--http', 'on', '--http-port', '0', '--http-url-file', urlFile,
    ...(token ? ['--operator-token-file', tokenFile] : []),
    ...(o.monitorArgs ?? []),
  ]);
  start('vessel', [bin('vessel'), ...scenario, ...common]);
  start('follower', [
    bin('follower'), ...scenario, ...common,
    '--safe-after-s', '3', '--safe-policy', 'break_away', '--break-away-distance-m', '5',
  ]);
  start('leader', [bin('leader'), ...scenario, ...common]);
  if (o.traffic) {
    start('traffic', [
      bin('traffic'), '--vessels', String(o.traffic), ...common, ...(o.trafficArgs ?? []),
    ]);
  }

  const url = await waitFor(
    'the monitor to write its console URL',
    () => {
      if (!procs.monitor.running) {
        throw new Error(`the monitor exited (code ${procs.monitor.code}):\n${procs.monitor.tail()}`);
      }
      try {
        const text = fs.readFileSync(urlFile, 'utf8');
        return text.endsWith('\n') ? text.trim() : null;
      } catch {
        return null;
      }
    },
    { timeoutMs: 20000, intervalMs: 50 },
  );
  const stream = new StatusStream(statusFile);
  const logs = () =>
    Object.values(procs)
      .map((p) => `---- ${p.name} (${p.log}) ----\n${p.tail(12)}`)
      .join('\n');
  return { dir, domain, url, token, procs, stream, statusFile, timeScale, logs };
}

// ---- the browser ---------------------------------------------------------------------------

/** Launches headless chromium (registered for clean-up). */
export async function launchBrowser() {
  const require = createRequire(path.join(env('ALONGSIDE_NODE_MODULES'), 'package.json'));
  const { chromium } = require('playwright-core');
  const browser = await chromium.launch({
    executablePath: chromiumPath(),
    headless: true,
    args: ['--no-sandbox'],
  });
  onCleanup(() => browser.close());
  return browser;
}

/** Opens the console and waits until its event stream is live and a state has come. */
export async function openConsole(browser, url, { width = 1600, height = 1000 } = {}) {
  const context = await browser.newContext({ viewport: { width, height } });
  const page = await context.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('console', (m) => {
    if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
  });
  page.problems = problems;
  await page.goto(url);
  await waitFor(
    'the console to be live with a state',
    async () =>
      (await page.getByTestId('connection').textContent()).trim() === 'live' &&
      (await hooks(page)).states > 0,
    { timeoutMs: 20000 },
  );
  return page;
}

/** window.alongsideConsole, copied out of the page (drawn and frameMs included). */
export async function hooks(page) {
  return page.evaluate(() => {
    const c = window.alongsideConsole;
    if (!c) return { frames: 0, states: 0, fleets: 0, drawn: [], frameMs: [] };
    return {
      frames: c.frames,
      states: c.states,
      fleets: c.fleets,
      drawn: Array.from(c.drawn ?? []).map((d) => ({ ...d })),
      frameMs: Array.from(c.frameMs ?? []),
    };
  });
}

/** Enters the operator token in the page and waits until the read-only banner is gone. */
export async function enterToken(page, token) {
  await page.getByTestId('token-input').fill(token);
  await page.getByTestId('token-save').click();
  await waitFor('the read-only banner to go once the token is saved', async () =>
    !(await page.getByTestId('read-only-banner').isVisible()));
}

/**
 * Clicks a command button, confirms it, waits for the server's answer to the page's POST and
 * returns the result the page shows ("accepted #N", "refused (401): ...").
 */
export async function command(page, testid) {
  await page.getByTestId(testid).click();
  await page.getByTestId('confirm-dialog').waitFor({ state: 'visible', timeout: 5000 });
  const answered = page.waitForResponse(
    (r) => r.url().endsWith('/api/command') && r.request().method() === 'POST', { timeout: 10000 });
  await page.getByTestId('confirm-yes').click();
  await page.getByTestId('confirm-dialog').waitFor({ state: 'hidden', timeout: 5000 });
  await answered;
  return waitFor(`the result of ${testid} in the page`, async () => {
    const t = (await page.getByTestId('cmd-result').textContent()).trim();
    return t !== '-' && !/sending/i.test(t) ? t : null;
  }, { timeoutMs: 5000, intervalMs: 50 });
}

/** Saves a screenshot of the page (or of one element) under figures/. */
export async function screenshot(target, file) {
  fs.mkdirSync(figuresDir(), { recursive: true });
  const p = path.join(figuresDir(), file);
  await target.screenshot({ path: p });
  console.log(`screenshot ${p}`);
  return p;
}

/**
 * True while the page shows the formation's links fresh (every link row of the leader, the
 * vessel and the follower "ok") and no stale-leader alarm active: the moment for a figure.
 */
export async function formationHealthy(page) {
  return page.evaluate(() => {
    const rows = [...document.querySelectorAll('[data-testid="link-row"]')]
      .filter((r) => r.getAttribute('data-key') !== '0');
    const gap = document.querySelector('[data-testid="alarm"][data-kind="report_gap"][data-active="true"]');
    return rows.length > 0 && rows.every((r) => r.getAttribute('data-state') === 'ok') && !gap;
  });
}

/**
 * A screenshot for the docs, taken while the formation is healthy (a screenshot costs CPU, and
 * on a two-core host the fleet may stall meanwhile: retried, up to 5 times, until the page was
 * healthy just before and just after it).
 */
export async function figure(page, target, file) {
  for (let i = 0; i < 5; ++i) {
    await waitFor('a healthy formation for the figure', () => formationHealthy(page),
      { timeoutMs: 20000 });
    await sleep(300);
    const p = await screenshot(target, file);
    if (await formationHealthy(page)) return p;
  }
  return path.join(figuresDir(), file);
}

/** The pixels of the canvas inside a uPlot container, as a data URL (to see it change). */
export async function plotPixels(page, testid) {
  return page.evaluate((id) => {
    const el = document.querySelector(`[data-testid="${id}"] canvas`);
    return el ? el.toDataURL() : null;
  }, testid);
}

export { assert };
