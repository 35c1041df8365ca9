// The fleet console page (docs/console.md): plan view, fleet list, coordination panel, link
// health, alarms and operator commands, fed by the monitor's Server-Sent Events.
//
// Units: everything on the wire is SI and radians (local NED frame of hello.origin: north_m,
// east_m, headings from the frame's north in rad). The conversions to what an operator reads
// (knots, degrees, compass bearings, mm) live in units.js and nowhere else.
// The page never puts the operator token in a URL: it is kept in sessionStorage and sent only
// in the Authorization header of the two POSTs.
//
// Performance: the plan view redraws every animation frame. Vessel data are kept in typed
// arrays (struct of arrays), rebuilt once per `fleet` event; a frame culls off-screen vessels,
// batches all traffic hulls into one path and all trail segments of one age into one path, and
// allocates nothing per vessel.

import {
  RAD_TO_DEG,
  DEG_TO_RAD,
  NA,
  compassDeg,
  wrapDeg180,
  isNum,
  fmtKn,
  fmtCompass,
  fmtMm,
  fmtDegSigned,
  fmtAge,
  fmtMetres,
  fmtGrid,
  fmtLatLon,
  shipTypeText,
  LocalNed,
  niceStep,
  niceMinutes,
} from './units.js';

// ---------------------------------------------------------------------------------------------
// small DOM helpers
const $ = (id) => document.getElementById(id);
/** Sets text only when it changed (avoids style/layout work at 10 Hz). */
function setText(el, text) {
  if (el.__text !== text) {
    el.__text = text;
    el.textContent = text;
  }
}
function setClass(el, cls) {
  if (el.__cls !== cls) {
    el.__cls = cls;
    el.className = cls;
  }
}
/**
 * Runs fn(latest value) at most once per `ms` (leading and trailing): a panel fed at 10 Hz
 * redraws at most 1000 / ms times a second and always ends on the newest value.
 */
function throttled(owner, ms, value, fn) {
  owner.__latest = value;
  if (owner.__timer) return;
  const wait = Math.max(0, (owner.__last || 0) + ms - performance.now());
  owner.__timer = setTimeout(() => {
    owner.__timer = 0;
    owner.__last = performance.now();
    fn(owner.__latest);
  }, wait);
}
function setAttr(el, name, value) {
  if (el.getAttribute(name) !== value) el.setAttribute(name, value);
}

// ---------------------------------------------------------------------------------------------
// the store: what the server has said
const store = {
  hello: null,
  state: null,
  stateWallMs: 0,
  fleetT: null,
  frames: 0,
  states: 0,
  fleets: 0,
  frame: new LocalNed(63.45, 10.38),
};

/**
 * The fleet as a struct of arrays (one index per row of the newest `fleet` event). NaN stands
 * for 'not available' in the numeric arrays; -1 for a missing ship type.
 */
const fleet = {
  n: 0,
  cap: 0,
  mmsi: new Int32Array(0),
  north: new Float64Array(0),
  east: new Float64Array(0),
  heading: new Float64Array(0),
  cog: new Float64Array(0),
  sog: new Float64Array(0),
  age: new Float64Array(0),
  length: new Float32Array(0),
  beam: new Float32Array(0),
  shipType: new Int16Array(0),
  role: new Uint8Array(0), // ROLE_*
  slot: new Int32Array(0), // trail slot
  names: [], // string or null
  search: [], // lower-case "name mmsi" for the filter
  index: new Map(), // mmsi -> row
};
const ROLE_TRAFFIC = 0;
const ROLE_LEADER = 1;
const ROLE_VESSEL = 2;

function growFleet(cap) {
  const grow = (A, old) => {
    const a = new A(cap);
    a.set(old.subarray(0, Math.min(old.length, cap)));
    return a;
  };
  fleet.mmsi = grow(Int32Array, fleet.mmsi);
  fleet.north = grow(Float64Array, fleet.north);
  fleet.east = grow(Float64Array, fleet.east);
  fleet.heading = grow(Float64Array, fleet.heading);
  fleet.cog = grow(Float64Array, fleet.cog);
  fleet.sog = grow(Float64Array, fleet.sog);
  fleet.age = grow(Float64Array, fleet.age);
  fleet.length = grow(Float32Array, fleet.length);
  fleet.beam = grow(Float32Array, fleet.beam);
  fleet.shipType = grow(Int16Array, fleet.shipType);
  fleet.role = grow(Uint8Array, fleet.role);
  fleet.slot = grow(Int32Array, fleet.slot);
  fleet.cap = cap;
}

// Traffic trails: a short ring of positions per MMSI (one point per fleet event).
const TRAFFIC_TRAIL = 10;
const trails = {
  cap: 0,
  buf: new Float64Array(0), // [slot][k][N, E]
  len: new Uint8Array(0),
  head: new Uint8Array(0), // index of the newest point
  seen: new Uint32Array(0), // fleet epoch last seen
  byMmsi: new Map(), // mmsi -> slot
  free: [],
  epoch: 0,
  label: [], // per slot: "role name" last seen (to see when the list changed)
  changed: false, // a vessel came, went or was renamed in this fleet event
};
function growTrails(cap) {
  const buf = new Float64Array(cap * TRAFFIC_TRAIL * 2);
  buf.set(trails.buf);
  const len = new Uint8Array(cap);
  len.set(trails.len);
  const head = new Uint8Array(cap);
  head.set(trails.head);
  const seen = new Uint32Array(cap);
  seen.set(trails.seen);
  for (let s = cap - 1; s >= trails.cap; --s) trails.free.push(s);
  Object.assign(trails, { cap, buf, len, head, seen });
}
function trailSlotFor(mmsi) {
  let s = trails.byMmsi.get(mmsi);
  if (s === undefined) {
    if (trails.free.length === 0) growTrails(Math.max(64, trails.cap * 2));
    s = trails.free.pop();
    trails.len[s] = 0;
    trails.head[s] = 0;
    trails.byMmsi.set(mmsi, s);
    trails.changed = true;
  }
  return s;
}
function trailPush(s, north, east) {
  const base = s * TRAFFIC_TRAIL * 2;
  const n = trails.len[s];
  if (n > 0) {
    const h = trails.head[s];
    const dn = trails.buf[base + h * 2] - north;
    const de = trails.buf[base + h * 2 + 1] - east;
    if (dn * dn + de * de < 1e-6) return; // not moved: keep the trail as it is
  }
  const h = n === 0 ? 0 : (trails.head[s] + 1) % TRAFFIC_TRAIL;
  trails.buf[base + h * 2] = north;
  trails.buf[base + h * 2 + 1] = east;
  trails.head[s] = h;
  if (n < TRAFFIC_TRAIL) trails.len[s] = n + 1;
}

/** Formation trails: long rings of the state's leader / vessel positions. */
class Trail {
  constructor(cap) {
    this.cap = cap;
    this.buf = new Float64Array(cap * 2);
    this.n = 0;
    this.head = -1;
  }
  clear() {
    this.n = 0;
    this.head = -1;
  }
  push(north, east) {
    if (this.n > 0) {
      const dn = this.buf[this.head * 2] - north;
      const de = this.buf[this.head * 2 + 1] - east;
      if (dn * dn + de * de < 1e-8) return;
    }
    this.head = (this.head + 1) % this.cap;
    this.buf[this.head * 2] = north;
    this.buf[this.head * 2 + 1] = east;
    if (this.n < this.cap) this.n++;
  }
}
const formationTrails = { leader: new Trail(4000), vessel: new Trail(4000) };

function onFleet(msg) {
  const cols = msg.columns;
  const rows = msg.vessels;
  if (!Array.isArray(cols) || !Array.isArray(rows)) {
    console.warn('fleet event without columns / vessels');
    return;
  }
  const c = (name) => cols.indexOf(name);
  const iM = c('mmsi'),
    iName = c('name'),
    iType = c('ship_type'),
    iRole = c('role');
  const iN = c('north_m'),
    iE = c('east_m'),
    iSog = c('sog_mps'),
    iCog = c('cog_rad');
  const iH = c('heading_rad'),
    iAge = c('age_s'),
    iL = c('length_m'),
    iB = c('beam_m');
  const num = (row, i) => (i >= 0 && isNum(row[i]) ? row[i] : NaN);
  if (rows.length > fleet.cap) growFleet(Math.max(rows.length, fleet.cap * 2, 256));
  const epoch = ++trails.epoch;
  fleet.index.clear();
  fleet.names.length = rows.length;
  fleet.search.length = rows.length;
  let n = 0;
  for (const row of rows) {
    const mmsi = iM >= 0 ? row[iM] : null;
    if (!isNum(mmsi)) continue;
    fleet.mmsi[n] = mmsi;
    const name = iName >= 0 && typeof row[iName] === 'string' ? row[iName].trim() : null;
    fleet.names[n] = name || null;
    fleet.search[n] = `${name ? name.toLowerCase() : ''} ${mmsi}`;
    const role = iRole >= 0 ? row[iRole] : null;
    fleet.role[n] =
      role === 'leader' ? ROLE_LEADER : role === 'vessel' ? ROLE_VESSEL : ROLE_TRAFFIC;
    fleet.north[n] = num(row, iN);
    fleet.east[n] = num(row, iE);
    fleet.heading[n] = num(row, iH);
    fleet.cog[n] = num(row, iCog);
    fleet.sog[n] = num(row, iSog);
    fleet.age[n] = num(row, iAge);
    fleet.length[n] = num(row, iL);
    fleet.beam[n] = num(row, iB);
    const t = num(row, iType);
    fleet.shipType[n] = Number.isNaN(t) ? -1 : t;
    fleet.index.set(mmsi, n);
    const s = trailSlotFor(mmsi);
    trails.seen[s] = epoch;
    const label = `${fleet.role[n]} ${name}`;
    if (trails.label[s] !== label) {
      trails.label[s] = label;
      trails.changed = true;
    }
    fleet.slot[n] = s;
    if (isNum(fleet.north[n]) && isNum(fleet.east[n])) trailPush(s, fleet.north[n], fleet.east[n]);
    ++n;
  }
  fleet.n = n;
  fleet.names.length = n;
  fleet.search.length = n;
  for (const [mmsi, s] of trails.byMmsi) {
    if (trails.seen[s] !== epoch) {
      trails.byMmsi.delete(mmsi);
      trails.free.push(s);
      trails.label[s] = undefined;
      trails.changed = true;
    }
  }
  store.fleetT = isNum(msg.t_s) ? msg.t_s : null;
  store.fleets++;
  fleetTable.onData();
  if (trails.changed) followSelect.sync();
  trails.changed = false;
}

// ---------------------------------------------------------------------------------------------
// the plan view
const COLORS = {
  bg: '#0c1117',
  grid: 'rgba(120, 140, 165, 0.22)',
  gridLabel: 'rgba(160, 175, 195, 0.75)',
  leader: '#5aa9ff',
  vessel: '#3ecf6e',
  traffic: '#9aa6b5',
  trafficFill: 'rgba(154, 166, 181, 0.35)',
  ref: '#ff6bd6',
  est: '#ffd166',
  sep: '#e8edf3',
  sepLow: '#e5484d',
  follow: '#ffffff',
};
const DASH_EST = [5, 4];
const DASH_SEP = [6, 4];
const DASH_REF = [2, 3];
const DASH_NONE = [];
const DEFAULT_HULL = Object.freeze({ length_m: 2, beam_m: 0.4 }); // unknown formation hull, m
const MIN_HULL_PX = 10; // below this hull length on screen, a fixed-size symbol instead
const VELOCITY_LEAD_S = 10; // the estimate's velocity vector: where it would be in 10 s
class PlanView {
  constructor(canvas, readout) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d', { alpha: false });
    this.readout = readout;
    this.w = 300;
    this.h = 300;
    this.dpr = 1;
    this.cN = 0;
    this.cE = 0; // view centre, m (local NED)
    this.scale = 40; // px per m
    this.follow = null; // MMSI or null
    this.grid = 'metres';
    this.autoFitted = false;
    this.userMoved = false;
    this.mouseX = -1;
    this.mouseY = -1;
    this.mouseIn = false;
    this.readoutDue = 0;
    this.drag = null;
    this.tmp = new Float64Array(2);
    this.tmp2 = new Float64Array(2);
    this.hullTmp = { length_m: 0, beam_m: 0 };
    // drawn-vessel list for window.alongsideConsole.drawn (typed, no per-frame allocation)
    this.drawnCap = 1024;
    this.drawnN = 0;
    this.drawnMmsi = new Int32Array(this.drawnCap);
    this.drawnX = new Float32Array(this.drawnCap);
    this.drawnY = new Float32Array(this.drawnCap);
    const lc = document.createElement('canvas');
    this.layer = {
      canvas: lc,
      ctx: lc.getContext('2d'),
      margin: 0,
      cN: 0,
      cE: 0,
      scale: 0,
      w: 0,
      h: 0,
      dpr: 0,
      epoch: -1,
      skipLeader: -1,
      skipVessel: -1,
      n: 0,
      any: false,
      cap: 0,
      mmsi: new Int32Array(0),
      x: new Float32Array(0),
      y: new Float32Array(0),
    };
    this.resize();
    new ResizeObserver(() => this.resize()).observe(canvas.parentElement);
    this.bindInput();
  }

  resize() {
    const r = this.canvas.parentElement.getBoundingClientRect();
    this.dpr = window.devicePixelRatio || 1;
    this.w = Math.max(50, Math.floor(r.width));
    this.h = Math.max(50, Math.floor(r.height));
    this.canvas.width = Math.round(this.w * this.dpr);
    this.canvas.height = Math.round(this.h * this.dpr);
  }

  // world (N, E) m -> screen px
  sx(east) {
    return this.w * 0.5 + (east - this.cE) * this.scale;
  }
  sy(north) {
    return this.h * 0.5 - (north - this.cN) * this.scale;
  }
  worldN(py) {
    return this.cN - (py - this.h * 0.5) / this.scale;
  }
  worldE(px) {
    return this.cE + (px - this.w * 0.5) / this.scale;
  }

  setFollow(mmsi, fromSelect) {
    this.follow = mmsi;
    if (mmsi !== null) {
      // keep the followed hull readable: about 1/8 of the view when it would overflow or vanish
      const len = this.knownLength(mmsi);
      const view = Math.min(this.w, this.h);
      const px = len * this.scale;
      if (len > 0 && (px > 0.4 * view || px < 0.01 * view))
        this.scale = Math.min(5000, Math.max(1e-4, view / (8 * len)));
    }
    if (!fromSelect) followSelect.set(mmsi);
    fleetTable.markFollowed(mmsi);
  }

  /** Zooms by `factor` keeping the world point under (px, py) fixed. */
  zoomAt(px, py, factor) {
    const s2 = Math.min(5000, Math.max(1e-4, this.scale * factor));
    if (this.follow === null) {
      const n = this.worldN(py);
      const e = this.worldE(px);
      this.scale = s2;
      this.cE = e - (px - this.w * 0.5) / s2;
      this.cN = n + (py - this.h * 0.5) / s2;
    } else {
      this.scale = s2;
    }
  }

  bindInput() {
    const cv = this.canvas;
    cv.addEventListener('pointerdown', (ev) => {
      if (ev.button !== 0) return;
      cv.setPointerCapture(ev.pointerId);
      this.drag = { x: ev.offsetX, y: ev.offsetY, moved: false, id: ev.pointerId };
    });
    cv.addEventListener('pointermove', (ev) => {
      this.mouseX = ev.offsetX;
      this.mouseY = ev.offsetY;
      this.mouseIn = true;
      const d = this.drag;
      if (!d || d.id !== ev.pointerId) return;
      const dx = ev.offsetX - d.x;
      const dy = ev.offsetY - d.y;
      if (!d.moved && Math.abs(dx) + Math.abs(dy) < 3) return;
      if (!d.moved) {
        d.moved = true;
        cv.classList.add('dragging');
        this.userMoved = true;
        if (this.follow !== null) this.setFollow(null, false);
      }
      this.cE -= dx / this.scale;
      this.cN += dy / this.scale;
      d.x = ev.offsetX;
      d.y = ev.offsetY;
    });
    const end = (ev) => {
      const d = this.drag;
      if (!d || d.id !== ev.pointerId) return;
      this.drag = null;
      cv.classList.remove('dragging');
      if (!d.moved && ev.type === 'pointerup') {
        const m = this.pick(ev.offsetX, ev.offsetY, 12);
        if (m !== null) this.setFollow(m, false);
      }
    };
    cv.addEventListener('pointerup', end);
    cv.addEventListener('pointercancel', end);
    cv.addEventListener('pointerleave', () => {
      this.mouseIn = false;
    });
    cv.addEventListener(
      'wheel',
      (ev) => {
        ev.preventDefault();
        const unit = ev.deltaMode === 1 ? 16 : ev.deltaMode === 2 ? 400 : 1;
        this.zoomAt(ev.offsetX, ev.offsetY, Math.exp(-ev.deltaY * unit * 0.0015));
      },
      { passive: false },
    );
  }

  /** The MMSI of the vessel drawn nearest to (px, py) within r px, or null. */
  pick(px, py, r) {
    let best = null;
    let bd = r * r;
    for (let i = 0; i < this.drawnN; ++i) {
      const dx = this.drawnX[i] - px;
      const dy = this.drawnY[i] - py;
      const d = dx * dx + dy * dy;
      if (d <= bd) {
        bd = d;
        best = this.drawnMmsi[i];
      }
    }
    return best;
  }

  addDrawn(mmsi, x, y) {
    if (x < 0 || y < 0 || x > this.w || y > this.h) return;
    if (this.drawnN === this.drawnCap) {
      const cap = this.drawnCap * 2;
      const m = new Int32Array(cap);
      m.set(this.drawnMmsi);
      const xs = new Float32Array(cap);
      xs.set(this.drawnX);
      const ys = new Float32Array(cap);
      ys.set(this.drawnY);
      this.drawnMmsi = m;
      this.drawnX = xs;
      this.drawnY = ys;
      this.drawnCap = cap;
    }
    this.drawnMmsi[this.drawnN] = mmsi;
    this.drawnX[this.drawnN] = x;
    this.drawnY[this.drawnN] = y;
    this.drawnN++;
  }

  /** Position (N, E) of a vessel into out, from the state (formation) or the fleet. */
  positionOf(mmsi, out) {
    const st = store.state;
    if (st) {
      const ship =
        st.leader && st.leader.mmsi === mmsi
          ? st.leader
          : st.vessel && st.vessel.mmsi === mmsi
            ? st.vessel
            : null;
      if (ship && isNum(ship.north_m) && isNum(ship.east_m)) {
        out[0] = ship.north_m;
        out[1] = ship.east_m;
        return true;
      }
    }
    const i = fleet.index.get(mmsi);
    if (i !== undefined && isNum(fleet.north[i]) && isNum(fleet.east[i])) {
      out[0] = fleet.north[i];
      out[1] = fleet.east[i];
      return true;
    }
    return false;
  }

  fit(points, minSpanM) {
    // points: flat [N, E, N, E, ...]
    if (points.length < 2) return false;
    let n0 = Infinity,
      n1 = -Infinity,
      e0 = Infinity,
      e1 = -Infinity;
    for (let i = 0; i < points.length; i += 2) {
      n0 = Math.min(n0, points[i]);
      n1 = Math.max(n1, points[i]);
      e0 = Math.min(e0, points[i + 1]);
      e1 = Math.max(e1, points[i + 1]);
    }
    const spanN = Math.max(n1 - n0, minSpanM);
    const spanE = Math.max(e1 - e0, minSpanM);
    this.cN = (n0 + n1) / 2;
    this.cE = (e0 + e1) / 2;
    this.scale = Math.min(5000, Math.max(1e-4, 0.85 * Math.min(this.w / spanE, this.h / spanN)));
    return true;
  }
  fitFormation() {
    const st = store.state;
    const pts = [];
    if (st)
      for (const s of [st.leader, st.vessel])
        if (s && isNum(s.north_m) && isNum(s.east_m)) pts.push(s.north_m, s.east_m);
    const d =
      st && st.follower && st.follower.reference && isNum(st.follower.reference.distance_m)
        ? st.follower.reference.distance_m
        : 1;
    return this.fit(pts, Math.max(6, 4 * d));
  }
  fitAll() {
    const pts = [];
    for (let i = 0; i < fleet.n; ++i)
      if (isNum(fleet.north[i]) && isNum(fleet.east[i])) pts.push(fleet.north[i], fleet.east[i]);
    const st = store.state;
    if (st)
      for (const s of [st.leader, st.vessel])
        if (s && isNum(s.north_m) && isNum(s.east_m)) pts.push(s.north_m, s.east_m);
    this.setFollow(null, false);
    this.fit(pts, 6);
  }

  onState(st) {
    for (const [key, ship] of [
      ['leader', st.leader],
      ['vessel', st.vessel],
    ]) {
      if (ship && isNum(ship.north_m) && isNum(ship.east_m))
        formationTrails[key].push(ship.north_m, ship.east_m);
    }
    if (!this.autoFitted && st.leader && isNum(st.leader.north_m)) {
      this.autoFitted = this.fitFormation();
      // start by following the leader (the formation stays in view); a drag or "free" ends it
      if (this.autoFitted && this.follow === null && !this.userMoved)
        this.setFollow(st.leader.mmsi, false);
    }
  }

  // -- drawing --------------------------------------------------------------------------------
  draw() {
    const ctx = this.ctx;
    const w = this.w,
      h = this.h;
    if (this.follow !== null && this.positionOf(this.follow, this.tmp)) {
      this.cN = this.tmp[0];
      this.cE = this.tmp[1];
    }
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    ctx.globalAlpha = 1;
    ctx.fillStyle = COLORS.bg;
    ctx.fillRect(0, 0, w, h);
    this.drawnN = 0;
    if (this.grid === 'latlon') this.drawGraticule();
    else this.drawGridMetres();
    this.drawTraffic();
    this.drawFormation();
    this.drawScaleBar();
    this.updateReadout();
  }

  drawGridMetres() {
    const ctx = this.ctx;
    const w = this.w,
      h = this.h,
      s = this.scale;
    const step = niceStep(70 / s);
    const e0 = Math.ceil(this.worldE(0) / step) * step;
    const n0 = Math.ceil(this.worldN(h) / step) * step;
    ctx.strokeStyle = COLORS.grid;
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let e = e0, k = 0; k < 200 && this.sx(e) <= w; e += step, ++k) {
      const x = Math.round(this.sx(e)) + 0.5;
      ctx.moveTo(x, 0);
      ctx.lineTo(x, h);
    }
    for (let n = n0, k = 0; k < 200 && this.sy(n) >= 0; n += step, ++k) {
      const y = Math.round(this.sy(n)) + 0.5;
      ctx.moveTo(0, y);
      ctx.lineTo(w, y);
    }
    ctx.stroke();
    ctx.fillStyle = COLORS.gridLabel;
    ctx.font = '10px sans-serif';
    ctx.textBaseline = 'bottom';
    ctx.textAlign = 'left';
    for (let e = e0, k = 0; k < 200 && this.sx(e) <= w; e += step, ++k) {
      ctx.fillText(`E ${fmtGrid(e, step)}`, this.sx(e) + 2, h - 2);
    }
    ctx.textBaseline = 'top';
    for (let n = n0, k = 0; k < 200 && this.sy(n) >= 0; n += step, ++k) {
      ctx.fillText(`N ${fmtGrid(n, step)}`, 2, this.sy(n) + 2);
    }
  }

  drawGraticule() {
    const ctx = this.ctx;
    const w = this.w,
      h = this.h;
    const fr = store.frame;
    const g = this.tmp2;
    // visible lat/lon range from the corners and edge midpoints
    let la0 = Infinity,
      la1 = -Infinity,
      lo0 = Infinity,
      lo1 = -Infinity;
    for (let i = 0; i <= 2; ++i)
      for (let j = 0; j <= 2; ++j) {
        fr.toGeodetic2d(this.worldN((h * j) / 2), this.worldE((w * i) / 2), g);
        la0 = Math.min(la0, g[0]);
        la1 = Math.max(la1, g[0]);
        lo0 = Math.min(lo0, g[1]);
        lo1 = Math.max(lo1, g[1]);
      }
    // step: about 80 px in latitude, in nice arc-minutes (or degrees)
    const degPerPx = (la1 - la0) / h;
    const rawMin = 80 * degPerPx * 60;
    const stepMin = niceMinutes(rawMin);
    const stepDeg = stepMin / 60;
    // meridians about as far apart on screen as the parallels: a wider step in longitude
    const lonStepMin = niceMinutes(rawMin / Math.max(0.05, Math.cos(fr.lat0 * DEG_TO_RAD)));
    const lonStep = lonStepMin / 60;
    const dec = Math.max(
      0,
      Math.min(6, -Math.floor(Math.log10(Math.min(stepMin, lonStepMin)) + 1e-9)),
    );
    ctx.strokeStyle = COLORS.grid;
    ctx.lineWidth = 1;
    ctx.beginPath();
    const SEG = 16;
    const p = this.tmp;
    const latStart = Math.ceil(la0 / stepDeg) * stepDeg;
    const lonStart = Math.ceil(lo0 / lonStep) * lonStep;
    let nLat = 0,
      nLon = 0;
    for (let la = latStart; la <= la1 && nLat < 100; la += stepDeg, ++nLat) {
      for (let k = 0; k <= SEG; ++k) {
        fr.toNed2d(la, lo0 + ((lo1 - lo0) * k) / SEG, p);
        const x = this.sx(p[1]),
          y = this.sy(p[0]);
        if (k === 0) ctx.moveTo(x, y);
        else ctx.lineTo(x, y);
      }
    }
    for (let lo = lonStart; lo <= lo1 && nLon < 100; lo += lonStep, ++nLon) {
      for (let k = 0; k <= SEG; ++k) {
        fr.toNed2d(la0 + ((la1 - la0) * k) / SEG, lo, p);
        const x = this.sx(p[1]),
          y = this.sy(p[0]);
        if (k === 0) ctx.moveTo(x, y);
        else ctx.lineTo(x, y);
      }
    }
    ctx.stroke();
    ctx.fillStyle = COLORS.gridLabel;
    ctx.font = '10px sans-serif';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'bottom';
    nLat = 0;
    for (let la = latStart; la <= la1 && nLat < 100; la += stepDeg, ++nLat) {
      fr.toNed2d(la, this.geoAtLeft(la), p);
      ctx.fillText(fmtLatLon(la, true, dec), 2, this.sy(p[0]) - 1);
    }
    ctx.textBaseline = 'bottom';
    nLon = 0;
    for (let lo = lonStart; lo <= lo1 && nLon < 100; lo += lonStep, ++nLon) {
      fr.toNed2d(this.geoAtBottom(), lo, p);
      ctx.fillText(fmtLatLon(lo, false, dec), this.sx(p[1]) + 2, h - 2);
    }
  }
  geoAtLeft() {
    store.frame.toGeodetic2d(this.cN, this.worldE(0), this.tmp2);
    return this.tmp2[1];
  }
  geoAtBottom() {
    store.frame.toGeodetic2d(this.worldN(this.h), this.cE, this.tmp2);
    return this.tmp2[0];
  }

  /** Adds a hull outline (bow forward) or, when too small, a fixed-size symbol to the path. */
  hullPath(ctx, x, y, hdg, lengthM, beamM) {
    const s = this.scale;
    const L = lengthM * s;
    const B = beamM * s;
    if (!Number.isFinite(hdg)) {
      const r = Math.max(3.5, Math.min(L, B) * 0.5);
      ctx.moveTo(x - r, y - r);
      ctx.lineTo(x + r, y - r);
      ctx.lineTo(x + r, y + r);
      ctx.lineTo(x - r, y + r);
      ctx.closePath();
      return r;
    }
    const sn = Math.sin(hdg),
      cs = Math.cos(hdg);
    // body (fwd, stbd) -> screen: dx = fwd sin + stbd cos, dy = -(fwd cos - stbd sin)
    if (L < MIN_HULL_PX) {
      ctx.moveTo(x + 9 * sn, y - 9 * cs);
      ctx.lineTo(x - 5 * sn + 4 * cs, y + 5 * cs + 4 * sn);
      ctx.lineTo(x - 5 * sn - 4 * cs, y + 5 * cs - 4 * sn);
      ctx.closePath();
      return 9;
    }
    const bw = Math.max(B, 3) * 0.5;
    const f = L * 0.5,
      sh = L * 0.2;
    ctx.moveTo(x + f * sn, y - f * cs);
    ctx.lineTo(x + sh * sn + bw * cs, y - sh * cs + bw * sn);
    ctx.lineTo(x - f * sn + bw * cs, y + f * cs + bw * sn);
    ctx.lineTo(x - f * sn - bw * cs, y + f * cs - bw * sn);
    ctx.lineTo(x + sh * sn - bw * cs, y - sh * cs - bw * sn);
    ctx.closePath();
    return f;
  }
  /** Heading line from the bow forward, into the current path. */
  headingLine(ctx, x, y, hdg, bowPx, lenPx) {
    const sn = Math.sin(hdg),
      cs = Math.cos(hdg);
    ctx.moveTo(x + bowPx * sn, y - bowPx * cs);
    ctx.lineTo(x + (bowPx + lenPx) * sn, y - (bowPx + lenPx) * cs);
  }

  /**
   * Traffic (every fleet row but the formation ships, which come from the state at 10 Hz) is
   * drawn into an offscreen layer a margin larger than the view, and composited with the pan
   * offset every frame. The layer is re-rendered when its inputs change: a fleet event (1 Hz),
   * a zoom, a resize, or the view moving past the margin. So a frame costs one drawImage
   * however many vessels there are.
   */
  drawTraffic() {
    const st = store.state;
    const skipLeader = st && st.leader ? st.leader.mmsi : -1;
    const skipVessel = st && st.vessel ? st.vessel.mmsi : -1;
    const L = this.layer;
    const m = L.margin;
    const dx = (L.cE - this.cE) * this.scale;
    const dy = -(L.cN - this.cN) * this.scale;
    if (
      L.epoch !== store.fleets ||
      L.scale !== this.scale ||
      L.w !== this.w ||
      L.h !== this.h ||
      L.dpr !== this.dpr ||
      L.skipLeader !== skipLeader ||
      L.skipVessel !== skipVessel ||
      Math.abs(dx) > 0.9 * m ||
      Math.abs(dy) > 0.9 * m
    ) {
      this.renderTrafficLayer(skipLeader, skipVessel);
      this.drawTrafficLayerAt(0, 0);
    } else {
      this.drawTrafficLayerAt(dx, dy);
    }
  }

  drawTrafficLayerAt(dx, dy) {
    const L = this.layer;
    const m = L.margin;
    if (L.n === 0 && !L.any) return;
    const ctx = this.ctx;
    ctx.drawImage(
      L.canvas,
      0,
      0,
      L.canvas.width,
      L.canvas.height,
      dx - m,
      dy - m,
      L.canvas.width / this.dpr,
      L.canvas.height / this.dpr,
    );
    const ox = dx - m,
      oy = dy - m;
    for (let k = 0; k < L.n; ++k) this.addDrawn(L.mmsi[k], L.x[k] + ox, L.y[k] + oy);
  }

  renderTrafficLayer(skipLeader, skipVessel) {
    const L = this.layer;
    const m = Math.max(200, Math.round(0.25 * Math.max(this.w, this.h)));
    const w = this.w + 2 * m,
      h = this.h + 2 * m,
      s = this.scale;
    const cw = Math.round(w * this.dpr),
      ch = Math.round(h * this.dpr);
    if (L.canvas.width !== cw || L.canvas.height !== ch) {
      L.canvas.width = cw;
      L.canvas.height = ch;
    }
    Object.assign(L, {
      margin: m,
      cN: this.cN,
      cE: this.cE,
      scale: s,
      w: this.w,
      h: this.h,
      dpr: this.dpr,
      epoch: store.fleets,
      skipLeader,
      skipVessel,
      n: 0,
      any: false,
    });
    const ctx = L.ctx;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, cw, ch);
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    const n = fleet.n;
    const N = fleet.north,
      E = fleet.east;
    const cE = this.cE,
      cN = this.cN,
      hw = w * 0.5,
      hh = h * 0.5;
    if (L.cap < n) {
      L.cap = Math.max(n, 2 * L.cap);
      L.mmsi = new Int32Array(L.cap);
      L.x = new Float32Array(L.cap);
      L.y = new Float32Array(L.cap);
    }
    // trails: one path per age
    ctx.lineWidth = 1;
    ctx.strokeStyle = COLORS.traffic;
    const buf = trails.buf;
    for (let k = 0; k < TRAFFIC_TRAIL - 1; ++k) {
      ctx.globalAlpha = 0.55 * (1 - k / (TRAFFIC_TRAIL - 1));
      ctx.beginPath();
      let any = false;
      for (let i = 0; i < n; ++i) {
        const mm = fleet.mmsi[i];
        if (mm === skipLeader || mm === skipVessel) continue;
        const sl = fleet.slot[i];
        const len = trails.len[sl];
        if (len <= k + 1) continue;
        const base = sl * TRAFFIC_TRAIL * 2;
        const a = (trails.head[sl] - k + TRAFFIC_TRAIL) % TRAFFIC_TRAIL;
        const b = (a - 1 + TRAFFIC_TRAIL) % TRAFFIC_TRAIL;
        const x1 = hw + (buf[base + a * 2 + 1] - cE) * s,
          y1 = hh - (buf[base + a * 2] - cN) * s;
        const x2 = hw + (buf[base + b * 2 + 1] - cE) * s,
          y2 = hh - (buf[base + b * 2] - cN) * s;
        if ((x1 < 0 && x2 < 0) || (x1 > w && x2 > w) || (y1 < 0 && y2 < 0) || (y1 > h && y2 > h))
          continue;
        if (Math.abs(x1 - x2) + Math.abs(y1 - y2) < 0.5) continue;
        ctx.moveTo(x1, y1);
        ctx.lineTo(x2, y2);
        any = true;
      }
      if (any) {
        ctx.stroke();
        L.any = true;
      }
    }
    ctx.globalAlpha = 1;
    // hulls / symbols, batched into one path
    ctx.beginPath();
    let visible = 0;
    for (let i = 0; i < n; ++i) {
      const mm = fleet.mmsi[i];
      if (mm === skipLeader || mm === skipVessel) continue;
      const nn = N[i],
        ee = E[i];
      if (nn !== nn || ee !== ee) continue; // NaN: no position
      const x = hw + (ee - cE) * s,
        y = hh - (nn - cN) * s;
      let len = fleet.length[i],
        beam = fleet.beam[i];
      if (!(len > 0)) len = 0;
      if (!(beam > 0)) beam = len * 0.18;
      const r = Math.max(12, len * s);
      if (x < -r || x > w + r || y < -r || y > h + r) continue;
      let hd = fleet.heading[i];
      if (hd !== hd) hd = fleet.cog[i];
      this.hullPath(ctx, x, y, hd, len, beam);
      L.mmsi[L.n] = mm;
      L.x[L.n] = x;
      L.y[L.n] = y;
      L.n++;
      ++visible;
    }
    if (visible > 0) {
      ctx.fillStyle = COLORS.trafficFill;
      ctx.fill();
      ctx.strokeStyle = COLORS.traffic;
      ctx.lineWidth = 1;
      ctx.stroke();
    }
    // heading lines (true heading only, as on a chart display)
    ctx.beginPath();
    for (let i = 0; i < n; ++i) {
      const hd = fleet.heading[i];
      if (hd !== hd) continue;
      const mm = fleet.mmsi[i];
      if (mm === skipLeader || mm === skipVessel) continue;
      const x = hw + (E[i] - cE) * s,
        y = hh - (N[i] - cN) * s;
      if (x < -40 || x > w + 40 || y < -40 || y > h + 40 || x !== x || y !== y) continue;
      const len = fleet.length[i] > 0 ? fleet.length[i] * s : 0;
      const bow = len < MIN_HULL_PX ? 9 : len * 0.5;
      this.headingLine(ctx, x, y, hd, bow, Math.max(10, len * 0.6));
    }
    ctx.stroke();
    // names, when few are in view
    if (visible > 0 && visible <= 150) {
      ctx.fillStyle = COLORS.gridLabel;
      ctx.font = '10px sans-serif';
      ctx.textAlign = 'left';
      ctx.textBaseline = 'middle';
      for (let i = 0; i < n; ++i) {
        const mm = fleet.mmsi[i];
        if (mm === skipLeader || mm === skipVessel || fleet.role[i] !== ROLE_TRAFFIC) continue;
        const x = hw + (E[i] - cE) * s,
          y = hh - (N[i] - cN) * s;
        if (!(x >= 0 && x <= w && y >= 0 && y <= h)) continue;
        const len = fleet.length[i] > 0 ? fleet.length[i] * s : 0;
        ctx.fillText(fleet.names[i] || String(mm), x + Math.max(10, len * 0.5) + 3, y);
      }
    }
    L.any = L.any || visible > 0;
  }

  drawTrail(trail, color) {
    if (trail.n < 2) return;
    const ctx = this.ctx;
    const s = this.scale;
    const hw = this.w * 0.5,
      hh = this.h * 0.5;
    const cE = this.cE,
      cN = this.cN;
    const buf = trail.buf;
    const cap = trail.cap;
    const BUCKETS = 10;
    const per = Math.ceil(trail.n / BUCKETS);
    ctx.strokeStyle = color;
    ctx.lineWidth = 1.5;
    let idx = trail.head;
    for (let b = 0; b < BUCKETS; ++b) {
      const start = b * per;
      if (start >= trail.n - 1) break;
      const end = Math.min(trail.n - 1, start + per);
      ctx.globalAlpha = 0.85 * (1 - b / BUCKETS);
      ctx.beginPath();
      let px = hw + (buf[idx * 2 + 1] - cE) * s,
        py = hh - (buf[idx * 2] - cN) * s;
      ctx.moveTo(px, py);
      for (let k = start; k < end; ++k) {
        idx = (idx - 1 + cap) % cap;
        const x = hw + (buf[idx * 2 + 1] - cE) * s,
          y = hh - (buf[idx * 2] - cN) * s;
        if (Math.abs(x - px) + Math.abs(y - py) < 0.7 && k < end - 1) continue;
        ctx.lineTo(x, y);
        px = x;
        py = y;
      }
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
  }

  /** The hull length, m, from hello.hulls or the fleet's AIS dimensions; 0 if unknown. */
  knownLength(mmsi) {
    const hulls = store.hello && store.hello.hulls;
    const hh = hulls && hulls[String(mmsi)];
    if (hh && isNum(hh.length_m)) return hh.length_m;
    const i = fleet.index.get(mmsi);
    return i !== undefined && fleet.length[i] > 0 ? fleet.length[i] : 0;
  }

  hullOf(mmsi) {
    const hulls = store.hello && store.hello.hulls;
    const hh = hulls && hulls[String(mmsi)];
    if (hh && isNum(hh.length_m) && isNum(hh.beam_m)) return hh;
    const i = fleet.index.get(mmsi);
    if (i !== undefined && fleet.length[i] > 0) {
      const o = this.hullTmp; // reused: no allocation per frame
      o.length_m = fleet.length[i];
      o.beam_m = fleet.beam[i] > 0 ? fleet.beam[i] : fleet.length[i] * 0.18;
      return o;
    }
    return DEFAULT_HULL;
  }

  drawShip(ship, color, label) {
    const ctx = this.ctx;
    const s = this.scale;
    const x = this.sx(ship.east_m),
      y = this.sy(ship.north_m);
    const hull = this.hullOf(ship.mmsi);
    const hd = isNum(ship.heading_rad)
      ? ship.heading_rad
      : isNum(ship.cog_rad)
        ? ship.cog_rad
        : NaN;
    ctx.beginPath();
    const bow = this.hullPath(ctx, x, y, hd, hull.length_m, hull.beam_m);
    ctx.globalAlpha = ship.stale ? 0.35 : 0.8;
    ctx.fillStyle = color;
    ctx.fill();
    ctx.globalAlpha = 1;
    ctx.strokeStyle = color;
    ctx.lineWidth = 1.5;
    ctx.stroke();
    if (Number.isFinite(hd)) {
      ctx.beginPath();
      this.headingLine(ctx, x, y, hd, bow, Math.max(14, hull.length_m * s * 0.6));
      ctx.stroke();
    }
    if (this.follow === ship.mmsi) this.ring(x, y, Math.max(bow, 8) + 5);
    ctx.fillStyle = color;
    ctx.font = '11px sans-serif';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    ctx.fillText(label, x + Math.max(bow, 9) + 4, y - 8);
    this.addDrawn(ship.mmsi, x, y);
  }

  ring(x, y, r) {
    const ctx = this.ctx;
    ctx.beginPath();
    ctx.arc(x, y, r, 0, 2 * Math.PI);
    ctx.strokeStyle = COLORS.follow;
    ctx.lineWidth = 1;
    ctx.setLineDash(DASH_REF);
    ctx.stroke();
    ctx.setLineDash(DASH_NONE);
  }

  drawFormation() {
    const ctx = this.ctx;
    const st = store.state;
    const s = this.scale;
    // the followed traffic vessel's ring
    if (
      this.follow !== null &&
      (!st ||
        ((!st.leader || st.leader.mmsi !== this.follow) &&
          (!st.vessel || st.vessel.mmsi !== this.follow)))
    ) {
      const i = fleet.index.get(this.follow);
      if (i !== undefined && isNum(fleet.north[i]))
        this.ring(
          this.sx(fleet.east[i]),
          this.sy(fleet.north[i]),
          Math.max(12, fleet.length[i] * s * 0.5 + 5),
        );
    }
    this.drawTrail(formationTrails.leader, COLORS.leader);
    this.drawTrail(formationTrails.vessel, COLORS.vessel);
    if (!st) return;
    const L = st.leader && isNum(st.leader.north_m) && isNum(st.leader.east_m) ? st.leader : null;
    const V = st.vessel && isNum(st.vessel.north_m) && isNum(st.vessel.east_m) ? st.vessel : null;
    // reference point x_r: where the vessel should be, with a faint outline of its hull there
    const r = st.reference_point;
    if (r && isNum(r.north_m) && isNum(r.east_m)) {
      const x = this.sx(r.east_m),
        y = this.sy(r.north_m);
      if (V && isNum(r.heading_rad)) {
        const hull = this.hullOf(V.mmsi);
        ctx.beginPath();
        this.hullPath(ctx, x, y, r.heading_rad, hull.length_m, hull.beam_m);
        ctx.strokeStyle = COLORS.ref;
        ctx.globalAlpha = 0.45;
        ctx.lineWidth = 1;
        ctx.setLineDash(DASH_REF);
        ctx.stroke();
        ctx.setLineDash(DASH_NONE);
        ctx.globalAlpha = 1;
      }
      ctx.beginPath();
      ctx.arc(x, y, 5, 0, 2 * Math.PI);
      ctx.moveTo(x - 8, y);
      ctx.lineTo(x + 8, y);
      ctx.moveTo(x, y - 8);
      ctx.lineTo(x, y + 8);
      ctx.strokeStyle = COLORS.ref;
      ctx.lineWidth = 1.5;
      ctx.stroke();
      ctx.fillStyle = COLORS.ref;
      ctx.font = '10px sans-serif';
      ctx.textAlign = 'left';
      ctx.textBaseline = 'top';
      ctx.fillText('x_r', x + 6, y + 4);
    }
    // the follower's estimate of the leader: outline + velocity vector (10 s lead)
    const est = st.estimate;
    if (est && isNum(est.north_m) && isNum(est.east_m)) {
      const x = this.sx(est.east_m),
        y = this.sy(est.north_m);
      const hull = L
        ? this.hullOf(L.mmsi)
        : store.hello
          ? this.hullOf(store.hello.leader_mmsi)
          : DEFAULT_HULL;
      ctx.beginPath();
      this.hullPath(
        ctx,
        x,
        y,
        isNum(est.heading_rad) ? est.heading_rad : NaN,
        hull.length_m,
        hull.beam_m,
      );
      ctx.strokeStyle = COLORS.est;
      ctx.lineWidth = 1.2;
      ctx.setLineDash(DASH_EST);
      ctx.stroke();
      ctx.setLineDash(DASH_NONE);
      if (isNum(est.velocity_north_mps) && isNum(est.velocity_east_mps)) {
        const x2 = this.sx(est.east_m + est.velocity_east_mps * VELOCITY_LEAD_S);
        const y2 = this.sy(est.north_m + est.velocity_north_mps * VELOCITY_LEAD_S);
        const dx = x2 - x,
          dy = y2 - y;
        const len = Math.hypot(dx, dy);
        if (len > 2) {
          const ux = dx / len,
            uy = dy / len;
          ctx.beginPath();
          ctx.moveTo(x, y);
          ctx.lineTo(x2, y2);
          ctx.moveTo(x2, y2);
          ctx.lineTo(x2 - 7 * ux + 4 * uy, y2 - 7 * uy - 4 * ux);
          ctx.moveTo(x2, y2);
          ctx.lineTo(x2 - 7 * ux - 4 * uy, y2 - 7 * uy + 4 * ux);
          ctx.strokeStyle = COLORS.est;
          ctx.lineWidth = 1.5;
          ctx.stroke();
        }
      }
    }
    // separation line, centre to centre, with its distance
    if (L && V) {
      const x1 = this.sx(L.east_m),
        y1 = this.sy(L.north_m),
        x2 = this.sx(V.east_m),
        y2 = this.sy(V.north_m);
      const sep =
        st.formation && isNum(st.formation.separation_m)
          ? st.formation.separation_m
          : Math.hypot(L.north_m - V.north_m, L.east_m - V.east_m);
      const minSep =
        store.hello && isNum(store.hello.min_separation_m) ? store.hello.min_separation_m : 0;
      const low = minSep > 0 && sep < minSep;
      ctx.beginPath();
      ctx.moveTo(x1, y1);
      ctx.lineTo(x2, y2);
      ctx.strokeStyle = low ? COLORS.sepLow : COLORS.sep;
      ctx.lineWidth = 1;
      ctx.setLineDash(DASH_SEP);
      ctx.globalAlpha = 0.8;
      ctx.stroke();
      ctx.setLineDash(DASH_NONE);
      ctx.globalAlpha = 1;
      const mx = (x1 + x2) / 2,
        my = (y1 + y2) / 2;
      const text = `${sep.toFixed(sep < 10 ? 2 : 1)} m`;
      ctx.font = '11px sans-serif';
      ctx.textAlign = 'center';
      ctx.textBaseline = 'middle';
      const tw = ctx.measureText(text).width;
      ctx.fillStyle = 'rgba(12, 17, 23, 0.8)';
      ctx.fillRect(mx - tw / 2 - 3, my - 8, tw + 6, 16);
      ctx.fillStyle = low ? COLORS.sepLow : COLORS.sep;
      ctx.fillText(text, mx, my);
    }
    if (L) this.drawShip(L, COLORS.leader, L.name || 'leader');
    if (V) this.drawShip(V, COLORS.vessel, V.name || 'vessel');
  }

  drawScaleBar() {
    const ctx = this.ctx;
    const s = this.scale;
    const m = niceStep(110 / s);
    const px = m * s;
    const x0 = 12,
      y0 = this.h - 22;
    ctx.fillStyle = 'rgba(12, 17, 23, 0.75)';
    ctx.fillRect(x0 - 6, y0 - 16, px + 12, 26);
    ctx.strokeStyle = COLORS.sep;
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(x0, y0 - 4);
    ctx.lineTo(x0, y0);
    ctx.lineTo(x0 + px, y0);
    ctx.lineTo(x0 + px, y0 - 4);
    ctx.stroke();
    ctx.fillStyle = COLORS.sep;
    ctx.font = '11px sans-serif';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'bottom';
    ctx.fillText(fmtMetres(m), x0 + px / 2, y0 - 3);
    // north arrow
    const nx = this.w - 18,
      ny = this.h - 40;
    ctx.beginPath();
    ctx.moveTo(nx, ny - 12);
    ctx.lineTo(nx + 5, ny + 4);
    ctx.lineTo(nx, ny);
    ctx.lineTo(nx - 5, ny + 4);
    ctx.closePath();
    ctx.fill();
    ctx.textBaseline = 'top';
    ctx.fillText('N', nx, ny + 6);
  }

  updateReadout() {
    const now = performance.now();
    if (now < this.readoutDue) return;
    this.readoutDue = now + 100;
    if (!this.mouseIn) {
      setText(this.readout, `scale ${fmtMetres(100 / this.scale)} / 100 px`);
      return;
    }
    const n = this.worldN(this.mouseY),
      e = this.worldE(this.mouseX);
    const dec = this.scale > 100 ? 3 : this.scale > 10 ? 2 : this.scale > 1 ? 1 : 0;
    store.frame.toGeodetic2d(n, e, this.tmp2);
    let text = `N ${n.toFixed(dec)} m  E ${e.toFixed(dec)} m\n${fmtLatLon(this.tmp2[0], true, 4)}  ${fmtLatLon(this.tmp2[1], false, 4)}`;
    const st = store.state;
    if (st && st.leader && isNum(st.leader.north_m)) {
      const dn = n - st.leader.north_m,
        de = e - st.leader.east_m;
      text += `\nfrom leader ${fmtMetres(Math.hypot(dn, de))} ${compassDeg(Math.atan2(de, dn)).toFixed(0).padStart(3, '0')}°`;
    }
    setText(this.readout, text);
  }
}

// ---------------------------------------------------------------------------------------------
// follow <select>: "" = free, the formation first, then every vessel of the fleet
const followSelect = {
  el: null,
  options: new Map(), // mmsi -> <option>
  init(el) {
    this.el = el;
    el.addEventListener('change', () => {
      const v = el.value;
      plan.setFollow(v === '' ? null : Number(v), true);
    });
  },
  label(mmsi, name, role) {
    const who = role === ROLE_LEADER ? 'leader: ' : role === ROLE_VESSEL ? 'vessel: ' : '';
    return `${who}${name || '(no name)'} (${mmsi})`;
  },
  ensure(mmsi, name, role) {
    let o = this.options.get(mmsi);
    if (!name && o) name = o.__name; // keep a name heard once (state or static data)
    const text = this.label(mmsi, name, role);
    if (!o) {
      o = document.createElement('option');
      o.value = String(mmsi);
      this.options.set(mmsi, o);
      if (role !== ROLE_TRAFFIC) this.el.insertBefore(o, this.el.options[1] || null);
      else this.el.appendChild(o);
    }
    if (o.text !== text) o.text = text;
    o.__name = name;
    o.__seen = this.epoch;
    return o;
  },
  epoch: 0,
  sync() {
    const ep = ++this.epoch;
    const h = store.hello;
    const st = store.state;
    if (h) {
      if (isNum(h.leader_mmsi))
        this.ensure(h.leader_mmsi, st && st.leader ? st.leader.name : null, ROLE_LEADER);
      if (isNum(h.vessel_mmsi))
        this.ensure(h.vessel_mmsi, st && st.vessel ? st.vessel.name : null, ROLE_VESSEL);
    }
    for (let i = 0; i < fleet.n; ++i) this.ensure(fleet.mmsi[i], fleet.names[i], fleet.role[i]);
    for (const [mmsi, o] of this.options) {
      if (o.__seen !== ep && mmsi !== plan.follow) {
        o.remove();
        this.options.delete(mmsi);
      }
    }
  },
  set(mmsi) {
    if (mmsi === null) {
      this.el.value = '';
      return;
    }
    const i = fleet.index.get(mmsi);
    this.ensure(
      mmsi,
      i !== undefined ? fleet.names[i] : null,
      i !== undefined ? fleet.role[i] : ROLE_TRAFFIC,
    );
    this.el.value = String(mmsi);
  },
};

// ---------------------------------------------------------------------------------------------
// the fleet list: sorted, filtered, virtualised (only the rows in view are in the DOM)
const FLEET_COLS = ['name', 'mmsi', 'ship_type', 'sog_mps', 'cog_rad', 'heading_rad', 'age_s'];
const fleetTable = {
  scroller: null,
  table: null,
  body: null,
  count: null,
  filterEl: null,
  order: new Int32Array(0),
  shown: 0,
  sortCol: 'mmsi',
  sortDir: 1,
  filter: '',
  rowH: 22,
  headH: 24,
  pool: [],
  topSpacer: null,
  bottomSpacer: null,
  renderQueued: false,
  followed: null,
  needMeasure: true,

  init() {
    this.scroller = $('fleet-scroll');
    this.table = $('fleet-table');
    this.body = $('fleet-body');
    this.count = $('fleet-count');
    this.filterEl = $('fleet-filter');
    this.topSpacer = this.spacer();
    this.bottomSpacer = this.spacer();
    this.body.append(this.topSpacer, this.bottomSpacer);
    this.scroller.addEventListener('scroll', () => this.queue(), { passive: true });
    new ResizeObserver(() => {
      this.needMeasure = true;
      this.queue();
    }).observe(this.scroller);
    this.filterEl.addEventListener('input', () => {
      this.filter = this.filterEl.value.trim().toLowerCase();
      this.rebuild();
      this.scroller.scrollTop = 0;
      this.queue();
    });
    for (const th of this.table.querySelectorAll('th[data-col]')) {
      th.addEventListener('click', () => {
        const col = th.dataset.col;
        if (this.sortCol === col) this.sortDir = -this.sortDir;
        else {
          this.sortCol = col;
          this.sortDir = 1;
        }
        this.markSort();
        this.rebuild();
        this.queue();
      });
    }
    this.body.addEventListener('click', (ev) => {
      const tr = ev.target.closest('tr[data-mmsi]');
      if (tr) plan.setFollow(Number(tr.dataset.mmsi), false);
    });
    this.markSort();
    this.rebuild();
    this.render();
  },
  spacer() {
    const tr = document.createElement('tr');
    tr.className = 'spacer';
    const td = document.createElement('td');
    td.colSpan = FLEET_COLS.length;
    tr.appendChild(td);
    return tr;
  },
  markSort() {
    for (const th of this.table.querySelectorAll('th[data-col]')) {
      if (th.dataset.col === this.sortCol)
        th.setAttribute('aria-sort', this.sortDir > 0 ? 'ascending' : 'descending');
      else th.removeAttribute('aria-sort');
    }
  },
  onData() {
    this.rebuild();
    this.queue();
  },
  markFollowed(mmsi) {
    this.followed = mmsi;
    this.queue();
  },
  queue() {
    if (this.renderQueued) return;
    this.renderQueued = true;
    requestAnimationFrame(() => {
      this.renderQueued = false;
      this.render();
    });
  },
  /** Filter and sort the row indices (once per fleet event, or on a sort / filter change). */
  rebuild() {
    const n = fleet.n;
    if (this.order.length < n) this.order = new Int32Array(Math.max(n, this.order.length * 2, 256));
    let m = 0;
    const f = this.filter;
    for (let i = 0; i < n; ++i) if (!f || fleet.search[i].includes(f)) this.order[m++] = i;
    this.shown = m;
    const dir = this.sortDir;
    const col = this.sortCol;
    let key = null;
    switch (col) {
      case 'mmsi':
        key = fleet.mmsi;
        break;
      case 'ship_type':
        key = fleet.shipType;
        break;
      case 'sog_mps':
        key = fleet.sog;
        break;
      case 'cog_rad':
        key = fleet.cog;
        break;
      case 'heading_rad':
        key = fleet.heading;
        break;
      case 'age_s':
        key = fleet.age;
        break;
      default:
        key = null;
    }
    const view = this.order.subarray(0, m);
    if (key) {
      const missing = col === 'ship_type' ? (v) => v < 0 : (v) => v !== v;
      view.sort((a, b) => {
        const va = key[a],
          vb = key[b];
        const ma = missing(va),
          mb = missing(vb);
        if (ma || mb) return ma === mb ? fleet.mmsi[a] - fleet.mmsi[b] : ma ? 1 : -1; // n/a last
        return va !== vb ? (va - vb) * dir : fleet.mmsi[a] - fleet.mmsi[b];
      });
    } else {
      const names = fleet.names;
      view.sort((a, b) => {
        const va = names[a],
          vb = names[b];
        if (!va || !vb) return !va && !vb ? fleet.mmsi[a] - fleet.mmsi[b] : !va ? 1 : -1;
        const c = va < vb ? -1 : va > vb ? 1 : 0;
        return c !== 0 ? c * dir : fleet.mmsi[a] - fleet.mmsi[b];
      });
    }
    const text = this.filter ? `${m} of ${n} vessels` : `${n} vessels`;
    setText(this.count, text);
    setAttr(this.count, 'data-shown', String(m));
    setAttr(this.count, 'data-total', String(n));
  },
  makeRow() {
    const tr = document.createElement('tr');
    tr.setAttribute('data-testid', 'fleet-row');
    tr.__cells = [];
    for (let c = 0; c < FLEET_COLS.length; ++c) {
      const td = document.createElement('td');
      if (c >= 3) td.className = 'num';
      tr.appendChild(td);
      tr.__cells.push(td);
    }
    return tr;
  },
  render() {
    const n = this.shown;
    const sc = this.scroller;
    // row and header heights: measured once rows exist, and again after a resize (a forced
    // layout on every render would cost more than the render)
    if (this.needMeasure && this.pool.length > 0 && this.pool[0].isConnected) {
      const hgt = this.pool[0].getBoundingClientRect().height;
      if (hgt > 4) this.rowH = hgt;
      const thead = this.table.tHead;
      if (thead) this.headH = thead.getBoundingClientRect().height;
      this.needMeasure = false;
    }
    const rowH = this.rowH;
    const top = Math.max(0, sc.scrollTop - this.headH);
    const OVERSCAN = 6;
    const first = Math.max(0, Math.floor(top / rowH) - OVERSCAN);
    const count = Math.min(n - first, Math.ceil(sc.clientHeight / rowH) + 2 * OVERSCAN + 1);
    while (this.pool.length < count) this.pool.push(this.makeRow());
    const tAgeExtra =
      store.state && isNum(store.state.t_s) && isNum(store.fleetT)
        ? Math.max(0, store.state.t_s - store.fleetT)
        : 0;
    for (let k = 0; k < count; ++k) {
      const tr = this.pool[k];
      const i = this.order[first + k];
      const mmsi = fleet.mmsi[i];
      const role = fleet.role[i];
      const cells = tr.__cells;
      setAttr(tr, 'data-mmsi', String(mmsi));
      setClass(
        tr,
        (role === ROLE_LEADER ? 'role-leader' : role === ROLE_VESSEL ? 'role-vessel' : '') +
          (mmsi === this.followed ? ' followed' : ''),
      );
      setCell(cells[0], fleet.names[i]);
      setCell(cells[1], String(mmsi));
      setCell(cells[2], shipTypeText(fleet.shipType[i] >= 0 ? fleet.shipType[i] : null));
      setCell(cells[3], fmtKn(fleet.sog[i]));
      setCell(cells[4], fmtCompass(fleet.cog[i]));
      setCell(cells[5], fmtCompass(fleet.heading[i]));
      setCell(cells[6], fmtAge(fleet.age[i] + tAgeExtra));
    }
    // DOM: [top spacer] rows [bottom spacer]; pooled rows beyond `count` are detached
    const body = this.body;
    let node = this.topSpacer.nextSibling;
    for (let k = 0; k < count; ++k) {
      const tr = this.pool[k];
      if (node !== tr) body.insertBefore(tr, node);
      else node = node.nextSibling;
    }
    while (node && node !== this.bottomSpacer) {
      const next = node.nextSibling;
      node.remove();
      node = next;
    }
    this.topSpacer.firstChild.style.height = `${first * rowH}px`;
    this.bottomSpacer.firstChild.style.height = `${Math.max(0, n - first - count) * rowH}px`;
    this.topSpacer.style.display = first > 0 ? '' : 'none';
    this.bottomSpacer.style.display = n - first - count > 0 ? '' : 'none';
  },
};
function setCell(td, text) {
  const t = text == null || text === '' ? NA : text;
  if (td.__text !== t) {
    td.__text = t;
    td.textContent = t;
    const na = t === NA;
    if (td.__na !== na) {
      td.__na = na;
      td.classList.toggle('na', na);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// coordination panel and the live plots (ring buffers of the last 5 min of scenario time)
const PLOT_WINDOW_S = 300;
const PLOT_H = 130;
const MODES = {
  coordinating: ['COORDINATING', 'mode-coordinating', ''],
  coasting: ['COASTING', 'mode-coasting', 'predicting the leader'],
  safe: ['SAFE', 'mode-safe', 'leader lost: holding a safe course'],
  rejoining: ['REJOINING', 'mode-rejoining', 're-entering the station'],
  waiting: ['WAITING', 'mode-waiting', 'no leader report yet'],
  unspecified: ['UNSPECIFIED', 'mode-unspecified', ''],
};
const SCHEMES = {
  observer_controller: 'observer-controller',
  virtual_vehicle: 'virtual vehicle',
  unspecified: 'unspecified',
};

/** Columns of plot data: plain arrays (uPlot reads null as a gap), trimmed to the window. */
class PlotBuffer {
  constructor(nSeries) {
    this.data = [[]];
    for (let i = 0; i < nSeries; ++i) this.data.push([]);
  }
  push(t, values) {
    const d = this.data;
    const ts = d[0];
    if (ts.length && t < ts[ts.length - 1] - 1e-6) this.clear(); // time went back: a new run
    if (ts.length && t <= ts[ts.length - 1]) return;
    ts.push(t);
    for (let i = 0; i < values.length; ++i) d[i + 1].push(isNum(values[i]) ? values[i] : null);
    let k = 0;
    while (k < ts.length && ts[k] < t - PLOT_WINDOW_S) ++k;
    if (k > 64 || (k > 0 && ts.length > 4000)) for (const col of d) col.splice(0, k);
  }
  clear() {
    for (const col of this.data) col.length = 0;
  }
}

const coord = {
  errBuf: new PlotBuffer(3),
  thrustBuf: new PlotBuffer(3),
  errPlot: null,
  thrustPlot: null,
  plotDue: 0,
  thrustRange: null,
  init() {
    const axis = {
      stroke: '#8a97a8',
      grid: { stroke: 'rgba(120,140,165,0.18)', width: 1 },
      ticks: { stroke: 'rgba(120,140,165,0.3)' },
    };
    const base = (title) => ({
      width: 320,
      height: PLOT_H,
      title: undefined,
      legend: { show: true, live: false },
      cursor: { show: false, drag: { x: false, y: false } },
      scales: { x: { time: false } },
      axes: [
        { ...axis, label: 'scenario time, s', labelSize: 16, size: 32 },
        { ...axis, label: title, labelSize: 16, space: 20 },
      ],
    });
    if (typeof window.uPlot !== 'function') {
      console.warn('uPlot not loaded: the live plots are off');
      return;
    }
    const eo = base('mm');
    eo.scales.deg = {};
    eo.axes.push({
      ...axis,
      scale: 'deg',
      side: 1,
      label: 'deg',
      labelSize: 16,
      space: 20,
      grid: { show: false },
    });
    eo.series = [
      { label: 't' },
      { label: 'along mm', stroke: '#5aa9ff', width: 1.5, points: { show: false } },
      { label: 'across mm', stroke: '#3ecf6e', width: 1.5, points: { show: false } },
      { label: 'heading °', stroke: '#ffd166', width: 1.5, scale: 'deg', points: { show: false } },
    ];
    this.errPlot = new window.uPlot(eo, this.errBuf.data, $('error-plot'));
    const to = base('N, N·m');
    to.scales.y = { range: (u, lo, hi) => this.thrustYRange(lo, hi) };
    to.series = [
      { label: 't' },
      { label: 'X N', stroke: '#5aa9ff', width: 1.5, points: { show: false } },
      { label: 'Y N', stroke: '#3ecf6e', width: 1.5, points: { show: false } },
      { label: 'N N·m', stroke: '#ffd166', width: 1.5, points: { show: false } },
    ];
    this.thrustPlot = new window.uPlot(to, this.thrustBuf.data, $('thrust-plot'));
    const ro = new ResizeObserver(() => this.sizePlots());
    ro.observe($('error-plot'));
    this.sizePlots();
  },
  thrustYRange(lo, hi) {
    const lim = this.thrustRange;
    if (lim) return [-lim * 1.1, lim * 1.1];
    const m = Math.max(Math.abs(lo || 0), Math.abs(hi || 0), 0.1);
    return [-m * 1.1, m * 1.1];
  },
  sizePlots() {
    const w = Math.max(200, $('error-plot').clientWidth - 8);
    for (const p of [this.errPlot, this.thrustPlot])
      if (p && p.width !== w) p.setSize({ width: w, height: PLOT_H });
  },
  limits() {
    const st = store.state;
    const l =
      (st && st.thrust && st.thrust.limits) || (store.hello && store.hello.thrust_limits) || null;
    return l;
  },
  onState(st) {
    const f = st.follower;
    const modeEl = $('mode');
    if (f) {
      const m = MODES[f.mode] || [String(f.mode || '?').toUpperCase(), 'mode-unspecified', ''];
      setText(modeEl, m[0]);
      setClass(modeEl, `mode ${m[1]}`);
      setAttr(modeEl, 'data-mode', String(f.mode));
      let sub = m[2];
      if (f.broken_away) sub = sub ? `${sub}; broken away` : 'broken away';
      if (f.separation_alarm && isNum(f.nearest_follower_distance_m))
        sub = `${sub ? `${sub}; ` : ''}${f.nearest_follower_distance_m.toFixed(1)} m from ${f.nearest_follower_mmsi}`;
      if (f.pair_failed) sub = `${sub ? `${sub}; ` : ''}pair failed, not commanding`;
      if (isNum(f.age_s) && f.age_s > 2)
        sub = `${sub ? `${sub}; ` : ''}status ${f.age_s.toFixed(1)} s old`;
      setText($('mode-sub'), sub);
      setText($('scheme'), SCHEMES[f.scheme] || String(f.scheme));
      setText($('feedback'), f.feedback || '-');
      setText($('follower-id'), `follower ${f.follower_id}`);
      const ref = f.reference;
      if (ref && isNum(ref.distance_m)) {
        setText(
          $('station'),
          `${ref.distance_m.toFixed(2)} m at ${wrapDeg180(ref.bearing_rad * RAD_TO_DEG).toFixed(1)}°, offset ${(ref.heading_offset_rad * RAD_TO_DEG).toFixed(1)}°`,
        );
        commands.prefill(ref);
      }
      setText($('err-along'), fmtMm(f.along_error_m));
      setText($('err-across'), fmtMm(f.across_error_m));
      setText($('err-heading'), fmtDegSigned(f.heading_error_rad));
    } else {
      setText(modeEl, '-');
      setClass(modeEl, 'mode mode-none');
      setAttr(modeEl, 'data-mode', 'none');
      setText($('mode-sub'), 'no CoordinationStatus yet');
      setText($('scheme'), '-');
      setText($('err-along'), NA);
      setText($('err-across'), NA);
      setText($('err-heading'), NA);
    }
    const fm = st.formation;
    setText($('mon-along'), fm ? fmtMm(fm.along_m) : NA);
    setText($('mon-across'), fm ? fmtMm(fm.across_m) : NA);
    setText($('mon-heading'), fm ? fmtDegSigned(fm.heading_rad) : NA);
    const fs = st.formation_stats;
    let sepText = fm && isNum(fm.separation_m) ? `${fm.separation_m.toFixed(3)} m` : NA;
    if (fs && isNum(fs.min_separation_m))
      sepText += `  (min ${fs.min_separation_m.toFixed(3)} m at t = ${fs.min_separation_at_t_s.toFixed(1)} s)`;
    setText($('separation'), sepText);

    const th = st.thrust;
    const lim = this.limits();
    const axes = [
      ['x', 'force_x_n', 'surge_n', 'N'],
      ['y', 'force_y_n', 'sway_n', 'N'],
      ['z', 'moment_z_nm', 'yaw_nm', 'N·m'],
    ];
    for (const [k, field, limField, unit] of axes) {
      const v = th ? th[field] : null;
      const L = lim && isNum(lim[limField]) ? lim[limField] : null;
      const bar = $(`bar-${k}`);
      if (isNum(v)) {
        const frac = L ? Math.max(-1, Math.min(1, v / L)) : 0;
        setText(
          $(`thrust-${k}`),
          L
            ? `${v.toFixed(3)} ${unit} ${Math.round((100 * Math.abs(v)) / L)}%`
            : `${v.toFixed(3)} ${unit}`,
        );
        bar.style.left = frac >= 0 ? '50%' : `${50 + 50 * frac}%`;
        bar.style.width = `${50 * Math.abs(frac)}%`;
        bar.classList.toggle('sat', L !== null && Math.abs(v) >= 0.999 * L);
        bar.parentElement.title = L ? `limit ±${L} ${unit}` : 'no limit known';
      } else {
        setText($(`thrust-${k}`), NA);
        bar.style.width = '0';
      }
    }
    if (lim)
      this.thrustRange = Math.max(lim.surge_n || 0, lim.sway_n || 0, lim.yaw_nm || 0) || null;

    if (isNum(st.t_s)) {
      this.errBuf.push(
        st.t_s,
        f
          ? [f.along_error_m * 1000, f.across_error_m * 1000, f.heading_error_rad * RAD_TO_DEG]
          : [null, null, null],
      );
      this.thrustBuf.push(
        st.t_s,
        th ? [th.force_x_n, th.force_y_n, th.moment_z_nm] : [null, null, null],
      );
    }
    const now = performance.now();
    if (now >= this.plotDue && this.errPlot) {
      this.plotDue = now + 250;
      this.errPlot.setData(this.errBuf.data);
      this.thrustPlot.setData(this.thrustBuf.data);
    }
  },
};

// ---------------------------------------------------------------------------------------------
// link health
const LINK_COLS = 12;
const links = {
  rows: new Map(),
  onState(st) {
    throttled(this, 250, st, (x) => this.render(x));
  },
  render(st) {
    const body = $('link-body');
    const list = Array.isArray(st.links) ? st.links : [];
    const seen = new Set();
    let prev = null;
    for (const l of list) {
      const id = `${l.topic}:${l.key}`;
      seen.add(id);
      let tr = this.rows.get(id);
      if (!tr) {
        tr = document.createElement('tr');
        tr.setAttribute('data-testid', 'link-row');
        tr.__cells = [];
        for (let c = 0; c < LINK_COLS; ++c) {
          const td = document.createElement('td');
          if (c >= 3 && c <= 10) td.className = 'num';
          tr.appendChild(td);
          tr.__cells.push(td);
        }
        this.rows.set(id, tr);
      }
      const expectNext = prev ? prev.nextSibling : body.firstChild;
      if (expectNext !== tr) body.insertBefore(tr, expectNext);
      prev = tr;
      const state = ['ok', 'late', 'stale', 'none'].includes(l.state) ? l.state : 'none';
      setAttr(tr, 'data-topic', String(l.topic));
      setAttr(tr, 'data-key', String(l.key));
      setAttr(tr, 'data-state', state);
      const c = tr.__cells;
      setText(c[0], String(l.topic));
      setText(c[1], l.key === 0 ? 'all traffic' : String(l.key));
      setText(c[2], l.role || '');
      setText(c[3], isNum(l.rate_hz) ? l.rate_hz.toFixed(1) : NA);
      setText(c[4], isNum(l.received) ? String(l.received) : NA);
      setText(c[5], isNum(l.lost) ? String(l.lost) : NA);
      setText(c[6], isNum(l.loss_fraction) ? `${(100 * l.loss_fraction).toFixed(1)}%` : NA);
      setText(c[7], isNum(l.deadline_missed) ? String(l.deadline_missed) : NA);
      setText(c[8], isNum(l.alive_writers) ? String(l.alive_writers) : NA);
      setText(c[9], isNum(l.latency_s) ? (1000 * l.latency_s).toFixed(1) : NA);
      setText(c[10], isNum(l.age_s) ? l.age_s.toFixed(2) : NA);
      setText(c[11], state);
      setClass(c[11], `st st-${state}`);
    }
    for (const [id, tr] of this.rows)
      if (!seen.has(id)) {
        tr.remove();
        this.rows.delete(id);
      }
  },
};

// ---------------------------------------------------------------------------------------------
// alarms
const ALARM_NAMES = {
  report_gap: 'stale leader',
  follower_safe: 'follower in SAFE mode',
  thrust_saturated: 'thrust saturated',
  separation_low: 'separation under the minimum',
  cpa: 'CPA / TCPA',
  outliers_rejected: 'outliers rejected',
  second_follower: 'second follower',
  unexpected_mmsi: 'unexpected MMSI',
  invalid_samples: 'invalid samples',
  commands_stale: 'vessel not under command',
};
const MAX_ALARMS_SHOWN = 200; // the rest are counted in a last line (a bridge panel scrolls too)
const alarms = {
  items: new Map(), // id -> <li>
  empty: null,
  more: null,
  onState(st) {
    throttled(this, 250, st, (x) => this.render(x));
  },
  render(st) {
    const list = $('alarm-list');
    const all = Array.isArray(st.alarms) ? st.alarms : [];
    // bridge order: active-unacknowledged, active-acknowledged, cleared-unacknowledged; alarms
    // before warnings; newest first
    const rank = (a) =>
      (a.active && !a.acked ? 0 : a.active ? 1 : 2) * 2 + (a.severity === 'warning' ? 1 : 0);
    const arr = all
      .slice()
      .sort(
        (a, b) =>
          rank(a) - rank(b) ||
          (b.raised_t_s || 0) - (a.raised_t_s || 0) ||
          (String(a.id) < String(b.id) ? -1 : 1),
      );
    const shown = arr.length > MAX_ALARMS_SHOWN ? arr.slice(0, MAX_ALARMS_SHOWN) : arr;
    const keep = new Set();
    for (const a of shown) keep.add(String(a.id));
    for (const [id, li] of this.items)
      if (!keep.has(id)) {
        li.remove();
        this.items.delete(id);
      }
    if (this.empty && shown.length) {
      this.empty.remove();
      this.empty = null;
    }
    let prev = null;
    for (const a of shown) {
      const id = String(a.id);
      let li = this.items.get(id);
      if (!li) {
        li = document.createElement('li');
        li.setAttribute('data-testid', 'alarm');
        li.setAttribute('data-id', id);
        li.innerHTML =
          '<span class="a-kind"></span><span class="a-detail"></span><span class="a-time"></span>';
        const btn = document.createElement('button');
        btn.type = 'button';
        btn.className = 'a-ack';
        btn.textContent = 'ack';
        btn.setAttribute('data-testid', 'alarm-ack');
        btn.addEventListener('click', () => commands.ack(id));
        li.appendChild(btn);
        li.__btn = btn;
        this.items.set(id, li);
      }
      const next = prev ? prev.nextSibling : list.firstChild;
      if (next !== li) list.insertBefore(li, next);
      prev = li;
      const key = `${a.kind}|${a.subject}|${a.severity}|${a.active}|${a.acked}|${a.detail}|${a.raised_t_s}|${a.acked_at_t_s}`;
      if (li.__key === key) continue; // nothing new: no DOM work
      li.__key = key;
      li.setAttribute('data-kind', String(a.kind));
      li.setAttribute('data-active', a.active ? 'true' : 'false');
      li.setAttribute('data-acked', a.acked ? 'true' : 'false');
      li.className = `alarm sev-${a.severity === 'warning' ? 'warning' : 'alarm'}`;
      const name = ALARM_NAMES[a.kind] || a.kind;
      setText(li.children[0], a.subject ? `${name}: ${a.subject}` : name);
      setText(li.children[1], a.detail || '');
      let t = isNum(a.raised_t_s) ? `raised t = ${a.raised_t_s.toFixed(1)} s` : '';
      t += a.active ? (a.acked ? ', acknowledged' : ', active') : ', cleared';
      if (a.acked && isNum(a.acked_at_t_s)) t += ` at ${a.acked_at_t_s.toFixed(1)} s`;
      setText(li.children[2], t);
      li.__btn.hidden = !!a.acked;
    }
    const hidden = arr.length - shown.length;
    if (hidden > 0) {
      if (!this.more) {
        this.more = document.createElement('li');
        this.more.className = 'empty';
      }
      setText(this.more, `... and ${hidden} more (older or acknowledged)`);
      if (list.lastChild !== this.more) list.appendChild(this.more);
    } else if (this.more) {
      this.more.remove();
      this.more = null;
    }
    if (!shown.length && !this.empty) {
      this.empty = document.createElement('li');
      this.empty.className = 'empty';
      this.empty.textContent = 'no alarms';
      list.appendChild(this.empty);
    }
    let active = 0,
      unacked = 0;
    for (const a of all) {
      if (a.active) ++active;
      if (!a.acked) ++unacked;
    }
    setText($('alarm-count'), all.length ? `${active} active, ${unacked} unacknowledged` : '');
  },
};

// ---------------------------------------------------------------------------------------------
// operator token, confirmation dialog, commands
const TOKEN_KEY = 'alongside.operator_token';
const LOGIN_KEY = 'alongside.login_id';
const INSECURE_TEXT =
  'INSECURE \u2014 DDS Security is off: anyone on the network can read, pose as a ship or command one';
const session = {
  get(key) {
    try {
      return sessionStorage.getItem(key) || '';
    } catch {
      return '';
    }
  },
  set(key, v) {
    try {
      if (v) sessionStorage.setItem(key, v);
      else sessionStorage.removeItem(key);
    } catch (e) {
      console.warn('sessionStorage unavailable', e);
    }
  },
};

// The monitor's DDS Security (hello.security): a red banner that cannot be dismissed when it
// is off, a small neutral indicator when it is on.
function showSecurity(h) {
  const sec = h && h.security && typeof h.security === 'object' ? h.security : null;
  const banner = $('security-banner');
  const status = $('security-status');
  if (!sec) {
    banner.hidden = true;
    status.setAttribute('data-mode', 'unknown');
    setText(status, 'security: -');
    return;
  }
  if (sec.mode === 'secured') {
    banner.hidden = true;
    status.setAttribute('data-mode', 'secured');
    const who = sec.identity || '?';
    setText(status, `secured \u00b7 ${who}${sec.role ? ` (${sec.role})` : ''}`);
    status.title = [
      sec.subject ? `certificate ${sec.subject}` : null,
      sec.not_after ? `valid until ${sec.not_after}` : null,
    ]
      .filter(Boolean)
      .join(', ');
  } else {
    const text = typeof sec.warning === 'string' && sec.warning ? sec.warning : INSECURE_TEXT;
    setText(banner, text);
    banner.hidden = false;
    status.setAttribute('data-mode', 'insecure');
    setText(status, 'INSECURE');
    status.title = text;
  }
}

const commands = {
  refused: false,
  prefilled: false,
  edited: false,
  pending: null,
  token() {
    return session.get(TOKEN_KEY);
  },
  init() {
    $('token-form').addEventListener('submit', (ev) => {
      ev.preventDefault();
      const v = $('token-input').value.trim();
      session.set(TOKEN_KEY, v);
      session.set(LOGIN_KEY, '');
      $('token-input').value = '';
      this.refused = false;
      this.banner();
      if (v) this.login(v);
      else this.loginResult('', null);
    });
    for (const id of ['cmd-distance', 'cmd-bearing-deg', 'cmd-heading-offset-deg']) {
      $(id).addEventListener('input', () => {
        this.edited = true;
      });
    }
    $('cmd-set-station').addEventListener('click', () => this.setStation());
    $('cmd-switch-scheme').addEventListener('click', () => {
      const scheme = $('cmd-scheme').value;
      this.confirm(`Switch the follower's scheme to ${SCHEMES[scheme] || scheme}?`, {
        command: 'switch_scheme',
        scheme,
      });
    });
    $('cmd-approach').addEventListener('click', () =>
      this.confirm('Start the approach to the station?', { command: 'approach' }),
    );
    $('cmd-break-away').addEventListener('click', () =>
      this.confirm(
        'Break away from the leader?\nThe follower glides out to its break-away station.',
        { command: 'break_away' },
      ),
    );
    $('confirm-yes').addEventListener('click', () => this.answer(true));
    $('confirm-no').addEventListener('click', () => this.answer(false));
    document.addEventListener('keydown', (ev) => {
      if (ev.key === 'Escape' && !$('confirm-dialog').hidden) this.answer(false);
    });
    this.banner();
  },
  prefill(ref) {
    if (this.prefilled || this.edited) return;
    this.prefilled = true;
    $('cmd-distance').value = ref.distance_m.toFixed(2);
    $('cmd-bearing-deg').value = wrapDeg180(ref.bearing_rad * RAD_TO_DEG).toFixed(1);
    $('cmd-heading-offset-deg').value = wrapDeg180(ref.heading_offset_rad * RAD_TO_DEG).toFixed(1);
  },
  loginResult(text, ok) {
    const el = $('login-result');
    el.textContent = text;
    el.className = `sub login-result ${ok === true ? 'ok' : ok === false ? 'err' : ''}`;
  },
  // POST /api/login: the server checks the token (and whether this monitor may command at
  // all) and answers a login id, sent with every later command for the audit log.
  async login(token) {
    this.loginResult('logging in...', null);
    let status = 0;
    let js = null;
    try {
      const res = await fetch('/api/login', {
        method: 'POST',
        headers: { 'Content-Type': 'application/json', Authorization: `Bearer ${token}` },
        body: '{}',
        cache: 'no-store',
        credentials: 'same-origin',
        redirect: 'error',
      });
      status = res.status;
      try {
        js = JSON.parse(await res.text());
      } catch {
        js = null;
      }
    } catch (e) {
      this.loginResult(`login not sent: ${e.message}`, false);
      return;
    }
    if (token !== this.token()) return; // another token was saved meanwhile
    if (status === 200 && js && js.ok) {
      session.set(LOGIN_KEY, typeof js.login_id === 'string' ? js.login_id : '');
      this.refused = false;
      this.loginResult(`logged in${js.login_id ? ` (#${js.login_id})` : ''}`, true);
    } else {
      this.refused = status === 401 || status === 403;
      const err = js && typeof js.error === 'string' ? js.error : `status ${status}`;
      this.loginResult(`login refused (${status}): ${err}`, false);
    }
    this.banner();
  },
  banner() {
    const el = $('read-only-banner');
    const h = store.hello;
    let why = null;
    if (h && h.read_only)
      why = `Read-only: ${
        typeof h.read_only_reason === 'string' && h.read_only_reason
          ? h.read_only_reason
          : 'the monitor has no operator token configured'
      }; every command is refused.`;
    else if (!this.token())
      why =
        'Read-only: no operator token set. Enter the operator token to send commands and acknowledge alarms.';
    else if (this.refused)
      why = 'Read-only: the server refused the operator token. Enter the right one.';
    el.hidden = why === null;
    if (why !== null) setText(el, why);
    setText(
      $('token-state'),
      this.token() ? (this.refused ? 'token refused' : 'token set') : 'no token',
    );
  },
  result(text, ok) {
    const el = $('cmd-result');
    el.textContent = text;
    el.className = `cmd-result ${ok === true ? 'ok' : ok === false ? 'err' : ''}`;
  },
  setStation() {
    const num = (id, field) => {
      const raw = $(id).value.trim();
      const v = Number(raw);
      if (raw === '' || !Number.isFinite(v))
        throw new Error(`${field}: not a number (${JSON.stringify(raw)})`);
      return v;
    };
    let d, b, o;
    try {
      d = num('cmd-distance', 'distance_m');
      b = wrapDeg180(num('cmd-bearing-deg', 'bearing'));
      o = wrapDeg180(num('cmd-heading-offset-deg', 'heading offset'));
      if (d <= 0) throw new Error(`distance_m: must be > 0 (${d})`);
    } catch (e) {
      this.result(e.message, false);
      return;
    }
    const side = b > 0 && b < 180 ? 'starboard' : b < 0 ? 'port' : b === 0 ? 'ahead' : 'astern';
    this.confirm(
      `Set the station to ${d.toFixed(2)} m at bearing ${b.toFixed(1)}° (${side}), heading offset ${o.toFixed(1)}°?\nThe follower moves there through dynamic synchronization.`,
      {
        command: 'set_station',
        distance_m: d,
        bearing_rad: b * DEG_TO_RAD,
        heading_offset_rad: o * DEG_TO_RAD,
      },
    );
  },
  confirm(text, body) {
    this.pending = body;
    $('confirm-text').textContent = text;
    $('confirm-dialog').hidden = false;
    $('confirm-yes').focus();
  },
  answer(yes) {
    const body = this.pending;
    this.pending = null;
    $('confirm-dialog').hidden = true;
    if (!body) return;
    if (!yes) {
      this.result('cancelled', null);
      return;
    }
    this.post('/api/command', { ...body, confirm: true }, (status, js) => {
      if (status === 202 && js && js.accepted) return [`accepted #${js.sequence_number}`, true];
      return null;
    });
  },
  ack(id) {
    this.post('/api/alarms/ack', { id }, (status) =>
      status === 200 ? [`acknowledged ${id}`, true] : null,
    );
  },
  async post(path, body, ok) {
    const headers = { 'Content-Type': 'application/json' };
    const token = this.token();
    if (token) headers.Authorization = `Bearer ${token}`;
    const loginId = session.get(LOGIN_KEY);
    if (token && loginId) headers['X-Alongside-Login'] = loginId;
    this.result('sending...', null);
    let status = 0;
    let js = null;
    let text = '';
    try {
      const res = await fetch(path, {
        method: 'POST',
        headers,
        body: JSON.stringify(body),
        cache: 'no-store',
        credentials: 'same-origin',
        redirect: 'error',
      });
      status = res.status;
      text = await res.text();
      try {
        js = JSON.parse(text);
      } catch {
        js = null;
      }
    } catch (e) {
      this.result(`not sent: ${e.message}`, false);
      return;
    }
    const good = ok(status, js);
    if (good) {
      this.result(good[0], good[1]);
      return;
    }
    if (status === 401 || status === 403) {
      this.refused = !!token;
      this.banner();
    }
    const err = js && typeof js.error === 'string' ? js.error : (text || '').slice(0, 200);
    this.result(`refused (${status}): ${err}`, false);
  },
};

// ---------------------------------------------------------------------------------------------
// the event stream
const conn = {
  es: null,
  retries: 0,
  timer: null,
  open: false,
  connect() {
    if (this.es) this.es.close();
    const es = new EventSource('/api/events');
    this.es = es;
    es.onopen = () => {
      this.open = true;
      this.show();
    };
    es.onerror = () => {
      this.open = false;
      this.show();
      if (es.readyState === EventSource.CLOSED) {
        // the browser gave up (e.g. a non-200 answer): try again ourselves
        clearTimeout(this.timer);
        this.retries++;
        this.timer = setTimeout(() => this.connect(), Math.min(10000, 1000 * this.retries));
      }
    };
    es.addEventListener('hello', (ev) => handle(ev, onHello));
    es.addEventListener('state', (ev) => handle(ev, onState));
    es.addEventListener('fleet', (ev) => handle(ev, onFleet));
    es.addEventListener('alarms', (ev) =>
      handle(ev, (m) => {
        if (Array.isArray(m.alarms)) alarms.onState(m);
      }),
    );
  },
  show() {
    const el = $('connection');
    setText(el, this.open ? 'live' : 'reconnecting');
    setClass(el, this.open ? 'conn-live' : 'conn-down');
  },
};
function handle(ev, fn) {
  let msg;
  try {
    msg = JSON.parse(ev.data);
  } catch (e) {
    console.warn(`malformed ${ev.type} event: ${e.message}`);
    return;
  }
  if (!msg || typeof msg !== 'object') {
    console.warn(`malformed ${ev.type} event: not an object`);
    return;
  }
  fn(msg);
}

function onHello(h) {
  store.hello = h;
  if (h.origin && isNum(h.origin.lat_deg) && isNum(h.origin.lon_deg))
    store.frame.set(h.origin.lat_deg, h.origin.lon_deg);
  const parts = [];
  if (h.scenario) parts.push(`scenario ${h.scenario}`);
  if (isNum(h.time_scale)) parts.push(`×${h.time_scale}`);
  if (h.version) parts.push(`v${h.version}`);
  setText($('scenario-meta'), parts.join('  '));
  showSecurity(h);
  commands.banner();
  followSelect.sync();
}

function onState(st) {
  const prev = store.state;
  store.state = st;
  store.stateWallMs = performance.now();
  store.states++;
  if (prev && isNum(prev.t_s) && isNum(st.t_s) && st.t_s < prev.t_s - 1) {
    formationTrails.leader.clear();
    formationTrails.vessel.clear(); // a new run
  }
  setText($('scenario-time'), isNum(st.t_s) ? st.t_s.toFixed(1) : '-');
  plan.onState(st);
  coord.onState(st);
  links.onState(st);
  // alarms ride in the state; a state without the field leaves the list as it is (so a server
  // may also send them as their own `alarms` event, only when they change)
  if (Array.isArray(st.alarms)) alarms.onState(st);
  if (!prev || (prev.leader && prev.leader.name) !== (st.leader && st.leader.name))
    followSelect.sync();
}

// ---------------------------------------------------------------------------------------------
// start-up, the frame loop and the test hooks
const plan = new PlanView($('plan'), $('plan-readout'));
followSelect.init($('plan-follow'));
$('plan-grid').addEventListener('change', (ev) => {
  plan.grid = ev.target.value === 'latlon' ? 'latlon' : 'metres';
});
$('plan-fit').addEventListener('click', () => plan.fitAll());
$('plan-fit-formation').addEventListener('click', () => {
  plan.setFollow(null, false);
  plan.fitFormation();
});
fleetTable.init();
coord.init();
commands.init();
conn.connect();
conn.show();

const FRAME_RING = 600;
const frameRing = new Float64Array(FRAME_RING);
let frameHead = 0;
let frameCount = 0;
let lastFrameTs = 0;
let drawError = false;
function frame(ts) {
  if (lastFrameTs > 0) {
    frameRing[frameHead] = ts - lastFrameTs;
    frameHead = (frameHead + 1) % FRAME_RING;
    if (frameCount < FRAME_RING) frameCount++;
  }
  lastFrameTs = ts;
  try {
    plan.draw();
  } catch (e) {
    if (!drawError) {
      drawError = true;
      console.error('plan view draw failed', e);
    }
  }
  store.frames++;
  // data age (the stream may be open while the monitor has nothing new)
  if (store.frames % 30 === 0) {
    const age = store.state ? (performance.now() - store.stateWallMs) / 1000 : null;
    setText(
      $('data-age'),
      age === null ? 'no state yet' : age > 2 ? `no state for ${age.toFixed(0)} s` : '',
    );
  }
  requestAnimationFrame(frame);
}
requestAnimationFrame(frame);

const api = Object.freeze({
  get frames() {
    return store.frames;
  },
  get states() {
    return store.states;
  },
  get fleets() {
    return store.fleets;
  },
  get drawn() {
    const out = new Array(plan.drawnN);
    for (let i = 0; i < plan.drawnN; ++i)
      out[i] = { mmsi: plan.drawnMmsi[i], x_px: plan.drawnX[i], y_px: plan.drawnY[i] };
    return out;
  },
  get frameMs() {
    const out = new Array(frameCount);
    const start = (frameHead - frameCount + FRAME_RING) % FRAME_RING;
    for (let i = 0; i < frameCount; ++i) out[i] = frameRing[(start + i) % FRAME_RING];
    return out;
  },
});
Object.defineProperty(window, 'alongsideConsole', {
  value: api,
  writable: false,
  configurable: false,
  enumerable: true,
});
