// The console under load (issue 6): the UNREP deployment plus alongside-traffic with 1,000
// simulated AIS vessels at 1 Hz, the console open in headless Debian chromium, measured over a
// window of wall time. Prints a table (and --json-out): the page's frame rate (median and 5th
// percentile of window.alongsideConsole.frameMs as fps, and frames per wall second), the
// monitor's CPU as a fraction of one core (/proc/PID/stat utime + stime over the window, and
// over 5 s before any console is open), its RSS, and the bytes per second of one console's
// event stream (/api/events, read by this script beside the page); chromium's and each fleet
// process's CPU for context.
//
//   node tests/bench/console_load.mjs [--window-s 30] [--warmup-s 5] [--vessels 1000]
//        [--rate-hz 1] [--time-scale 1] [--json-out FILE] [--smoke]
//        [--screenshot FILE]  (of the page at the end, under $ALONGSIDE_BROWSER_OUT/figures)
//        [--no-sse-count]   (no second event stream: the page is the only console)
//
// --vessels 0: no traffic (the baseline). --rate-hz is per scenario second, so the traffic is
// vessels x rate-hz x time-scale reports per wall second; the default time scale 1 is the
// real-time deployment (deploy/fleets/unrep_realtime.pbtxt): 1,000 reports per wall second.
// Targets: >= 30 fps (frames per wall second and median), monitor < 25 % of one core. A full
// run exits 2 when one is missed; --smoke (the CTest run, 8 s) only checks that the numbers are
// finite and the traffic arrived. Environment as the browser tests (tests/browser/harness.mjs).

import fs from 'node:fs';
import { execFileSync } from 'node:child_process';
import {
  assert, hooks, launchBrowser, openConsole, run, screenshot, sleep, startDeployment, waitFor,
} from '../browser/harness.mjs';

const TARGET_FPS = 30;
const TARGET_CPU = 0.25;

function args() {
  const o = {
    windowS: 30, warmupS: 5, vessels: 1000, rateHz: 1, timeScale: 1, jsonOut: null,
    screenshot: null, smoke: false, sseCount: true,
  };
  const a = process.argv.slice(2);
  const num = (i, name, min = Number.MIN_VALUE) => {
    const v = Number(a[i + 1]);
    if (!Number.isFinite(v) || v < min) {
      console.error(`console_load: ${name} needs a number >= ${min}, got ${JSON.stringify(a[i + 1])}`);
      process.exit(1);
    }
    return v;
  };
  for (let i = 0; i < a.length; ++i) {
    switch (a[i]) {
      case '--window-s': o.windowS = num(i++, '--window-s'); break;
      case '--warmup-s': o.warmupS = num(i++, '--warmup-s'); break;
      case '--vessels': o.vessels = Math.round(num(i++, '--vessels', 0)); break;
      case '--rate-hz': o.rateHz = num(i++, '--rate-hz'); break;
      case '--time-scale': o.timeScale = num(i++, '--time-scale'); break;
      case '--json-out': o.jsonOut = a[++i]; break;
      case '--screenshot': o.screenshot = a[++i]; break;
      case '--smoke': o.smoke = true; break;
      case '--no-sse-count': o.sseCount = false; break;
      case '--help':
        console.log(fs.readFileSync(new URL(import.meta.url), 'utf8').split('\n')
          .filter((l) => l.startsWith('//')).map((l) => l.slice(3)).join('\n'));
        process.exit(0);
        break;
      default:
        console.error(`console_load: unknown option ${a[i]} (--help lists them)`);
        process.exit(1);
    }
  }
  return o;
}

const clockTicks = Number(execFileSync('getconf', ['CLK_TCK']).toString().trim());

/** utime + stime of a process, s. */
function cpuSeconds(pid) {
  const stat = fs.readFileSync(`/proc/${pid}/stat`, 'utf8');
  const fields = stat.slice(stat.lastIndexOf(')') + 2).split(' ');
  // fields[0] is field 3 (state): utime is field 14, stime field 15.
  return (Number(fields[11]) + Number(fields[12])) / clockTicks;
}

/** The processes descended from `root` whose name starts with `prefix` (chromium's tree). */
function descendants(root, prefix) {
  const parent = new Map();
  const name = new Map();
  for (const d of fs.readdirSync('/proc')) {
    if (!/^\d+$/.test(d)) continue;
    try {
      const stat = fs.readFileSync(`/proc/${d}/stat`, 'utf8');
      name.set(Number(d), stat.slice(stat.indexOf('(') + 1, stat.lastIndexOf(')')));
      parent.set(Number(d), Number(stat.slice(stat.lastIndexOf(')') + 2).split(' ')[1]));
    } catch {
      /* gone */
    }
  }
  const out = [];
  for (const [pid] of parent) {
    for (let p = pid; p > 1; p = parent.get(p) ?? 0) {
      if (p === root) {
        if (name.get(pid).startsWith(prefix)) out.push(pid);
        break;
      }
    }
  }
  return out;
}

/** Summed utime + stime of processes, s (those that exit meanwhile count as 0). */
function cpuSecondsOf(pids) {
  let s = 0;
  for (const pid of pids) {
    try {
      s += cpuSeconds(pid);
    } catch {
      /* gone */
    }
  }
  return s;
}

/** VmRSS of a process, MiB. */
function rssMiB(pid) {
  const m = fs.readFileSync(`/proc/${pid}/status`, 'utf8').match(/VmRSS:\s+(\d+) kB/);
  return m ? Number(m[1]) / 1024 : NaN;
}

function quantile(sorted, q) {
  if (sorted.length === 0) return NaN;
  const pos = (sorted.length - 1) * q;
  const lo = Math.floor(pos);
  const hi = Math.ceil(pos);
  return sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo);
}

/** Reads /api/events and counts its bytes until stopped. */
function countSse(url) {
  const ctl = new AbortController();
  const counter = { bytes: 0, stop: () => ctl.abort() };
  (async () => {
    try {
      const res = await fetch(new URL('/api/events', url), { signal: ctl.signal });
      for await (const chunk of res.body) counter.bytes += chunk.length;
    } catch {
      /* aborted */
    }
  })();
  return counter;
}

const o = args();
run('console_load', (o.windowS + o.warmupS + 150) * 1000, async () => {
  const runS = o.windowS + o.warmupS + 120;
  const dep = await startDeployment({
    name: o.smoke ? 'load_smoke' : 'load', runS, timeScale: o.timeScale, traffic: o.vessels,
    trafficArgs: ['--rate-hz', String(o.rateHz), '--area-m', '6000', '--seed', '5'],
    statusPeriodS: 1,
  });
  const monitorPid = dep.procs.monitor.pid;

  // The traffic has arrived: the monitor's fleet holds every vessel.
  const expected = o.vessels + 2;
  await waitFor(`${expected} vessels in the monitor's fleet`, async () => {
    const st = await (await fetch(new URL('/api/state', dep.url))).json();
    return st.fleet_count >= expected ? st : null;
  }, { timeoutMs: 60000, intervalMs: 500 }).catch((e) => { throw new Error(`${e.message}\n${dep.logs()}`); });

  // The monitor with the traffic and no console, for comparison: 5 s.
  const idleCpu0 = cpuSeconds(monitorPid);
  const idleT0 = process.hrtime.bigint();
  await sleep(5000);
  const idleCpu = (cpuSeconds(monitorPid) - idleCpu0) / (Number(process.hrtime.bigint() - idleT0) / 1e9);

  const browser = await launchBrowser();
  const page = await openConsole(browser, dep.url);
  await waitFor(`${expected} vessels in the page's fleet list`, async () => {
    const t = await page.getByTestId('fleet-count').textContent();
    return Number((t.match(/\d+/) || ['0'])[0]) >= expected;
  }, { timeoutMs: 20000 });
  await sleep(o.warmupS * 1000);  // warm-up: a time to pass, not a condition to wait for

  // ---- the window --------------------------------------------------------------------------
  const sse = o.sseCount ? countSse(dep.url) : { bytes: NaN, stop: () => {} };
  if (o.sseCount) await sleep(1000);  // the stream's hello and first events out of the way
  const sse0 = sse.bytes;
  const t0 = process.hrtime.bigint();
  const cpu0 = cpuSeconds(monitorPid);
  const chromium = descendants(process.pid, 'chrom');
  const others = Object.fromEntries(Object.values(dep.procs).map((p) => [p.name, p.pid]));
  const othersCpu0 = Object.fromEntries(Object.entries(others).map(([n, pid]) => [n, cpuSecondsOf([pid])]));
  const chromiumCpu0 = cpuSecondsOf(chromium);
  const h0 = await hooks(page);
  const intervals = [];
  let lastFrames = h0.frames;
  let maxRss = rssMiB(monitorPid);
  const windowEnd = Date.now() + o.windowS * 1000;
  while (Date.now() < windowEnd) {
    await sleep(Math.min(2000, Math.max(0, windowEnd - Date.now())));
    const h = await hooks(page);
    // The intervals of the frames drawn since the last poll (the ring holds the last 600).
    const fresh = Math.min(h.frames - lastFrames, h.frameMs.length);
    intervals.push(...h.frameMs.slice(h.frameMs.length - fresh));
    lastFrames = h.frames;
    maxRss = Math.max(maxRss, rssMiB(monitorPid));
  }
  const wallS = Number(process.hrtime.bigint() - t0) / 1e9;
  const cpu1 = cpuSeconds(monitorPid);
  const chromiumCpu = (cpuSecondsOf(chromium) - chromiumCpu0) / wallS;
  const othersCpu = Object.fromEntries(Object.entries(others).map(([n, pid]) =>
    [n, (cpuSecondsOf([pid]) - othersCpu0[n]) / wallS]));
  const h1 = await hooks(page);
  const sseBytes = sse.bytes - sse0;
  sse.stop();
  const state = await (await fetch(new URL('/api/state', dep.url))).json();
  const trafficLink = (state.links || []).find((l) => l.role === 'traffic' && /position_report/.test(l.topic));
  if (o.screenshot) await screenshot(page, o.screenshot);

  // ---- figures -----------------------------------------------------------------------------
  const sorted = intervals.filter((x) => x > 0).sort((a, b) => a - b);
  const r = {
    vessels: o.vessels,
    reports_per_wall_s: o.vessels * o.rateHz * o.timeScale,
    time_scale: o.timeScale,
    window_s: wallS,
    fleet_count: state.fleet_count,
    traffic_rate_hz_at_monitor: trafficLink ? trafficLink.rate_hz : null,
    frames: h1.frames - h0.frames,
    frames_per_wall_s: (h1.frames - h0.frames) / wallS,
    fps_median: 1000 / quantile(sorted, 0.5),
    fps_p5: 1000 / quantile(sorted, 0.95),  // the 5th percentile of fps: the 95th of intervals
    frame_ms_max: sorted.length ? sorted[sorted.length - 1] : NaN,
    states_per_wall_s: (h1.states - h0.states) / wallS,
    fleets_per_wall_s: (h1.fleets - h0.fleets) / wallS,
    monitor_cpu_fraction: (cpu1 - cpu0) / wallS,
    monitor_cpu_fraction_no_console: idleCpu,
    monitor_rss_mib: rssMiB(monitorPid),
    monitor_rss_max_mib: maxRss,
    sse_bytes_per_s: sseBytes / wallS,
    chromium_cpu_fraction: chromiumCpu,
    chromium_processes: chromium.length,
  };
  const fpsOk = r.frames_per_wall_s >= TARGET_FPS && r.fps_median >= TARGET_FPS;
  const cpuOk = r.monitor_cpu_fraction < TARGET_CPU;
  const row = (name, value, unit, target = '') =>
    console.log(`| ${name.padEnd(36)} | ${String(value).padStart(12)} | ${unit.padEnd(8)} | ${target.padEnd(18)} |`);
  const f = (x, d = 1) => (Number.isFinite(x) ? x.toFixed(d) : String(x));
  console.log(`\nconsole load: ${o.vessels} AIS vessels at ${o.rateHz} Hz (scenario), time scale ${o.timeScale}, ` +
    `${f(wallS)} s window${o.smoke ? ' (smoke)' : ''}; load average ${fs.readFileSync('/proc/loadavg', 'utf8').split(' ').slice(0, 3).join(' ')}`);
  row('figure', 'value', 'unit', 'target');
  console.log(`|${'-'.repeat(38)}|${'-'.repeat(14)}|${'-'.repeat(10)}|${'-'.repeat(20)}|`);
  row('traffic reports sent', f(r.reports_per_wall_s, 0), '1/s');
  row('traffic received by the monitor', f(r.traffic_rate_hz_at_monitor ?? NaN, 0), '1/scn s');
  row('vessels in the fleet', r.fleet_count, '');
  row('page frames per wall second', f(r.frames_per_wall_s), 'fps', `>= ${TARGET_FPS} ${fpsOk ? 'ok' : 'MISSED'}`);
  row('page fps, median frame', f(r.fps_median), 'fps', `>= ${TARGET_FPS}`);
  row('page fps, 5th percentile frame', f(r.fps_p5), 'fps', '(reported)');
  row('page longest frame interval', f(r.frame_ms_max), 'ms');
  row('page state events per wall second', f(r.states_per_wall_s), '1/s');
  row('page fleet events per wall second', f(r.fleets_per_wall_s, 2), '1/s');
  row('monitor CPU, fraction of one core', f(r.monitor_cpu_fraction * 100), '%', `< ${TARGET_CPU * 100} % ${cpuOk ? 'ok' : 'MISSED'}`);
  row('monitor CPU before any console (5 s)', f(r.monitor_cpu_fraction_no_console * 100), '%');
  row('monitor RSS (end / max)', `${f(r.monitor_rss_mib)} / ${f(r.monitor_rss_max_mib)}`, 'MiB');
  row('event stream, one console', f(r.sse_bytes_per_s / 1024), 'KiB/s');
  row(`chromium CPU (${r.chromium_processes} processes)`, f(r.chromium_cpu_fraction * 100), '%');
  for (const [n, c] of Object.entries(othersCpu)) {
    if (n !== 'monitor') row(`${n} CPU`, f(c * 100), '%');
  }
  if (o.jsonOut) {
    fs.writeFileSync(o.jsonOut, `${JSON.stringify({ ...r, process_cpu_fraction: othersCpu, fps_ok: fpsOk, cpu_ok: cpuOk, load_average: fs.readFileSync('/proc/loadavg', 'utf8').trim() }, null, 2)}\n`);
  }

  for (const [k, v] of Object.entries(r)) {
    if (k !== 'traffic_rate_hz_at_monitor' && !(k === 'sse_bytes_per_s' && !o.sseCount)) assert.ok(Number.isFinite(v), `${k} is not finite: ${v}`);
  }
  assert.ok(r.fleet_count >= expected, `fleet ${r.fleet_count} < ${expected}`);
  assert.ok(r.frames > 0 && r.states_per_wall_s > 0, 'the page drew nothing or received nothing');
  assert.deepEqual(page.problems, [], 'the page logged errors');
  if (!o.smoke && !(fpsOk && cpuOk)) {
    throw Object.assign(new Error('a target was missed (see the table)'), { exitCode: 2 });
  }
});
