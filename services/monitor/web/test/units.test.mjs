// Unit tests of the console's units and geodesy (units.js), run by CTest as
// `node --test` (console_units). The geodesy reference values are GeographicLib 2.1's
// LocalCartesian about (63.45 N, 10.38 E, h = 0), as common/ais/local_ned_frame.cc uses it:
// forward = Forward(lat, lon, 0) -> [N, E] = [y_enu, x_enu]; reverse = the sea-surface point of
// [N, E] (up <- up - h, as to_geodetic_2d).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  compassDeg,
  wrapDeg180,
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
  NA,
} from '../units.js';

const close = (a, b, tol, what) =>
  assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b} (tol ${tol})`);

test('not available is n/a, never 511 deg or 102.3 kn', () => {
  for (const v of [null, undefined, NaN, Infinity, '1']) {
    assert.equal(fmtKn(v), NA);
    assert.equal(fmtCompass(v), NA);
    assert.equal(fmtMm(v), NA);
    assert.equal(fmtDegSigned(v), NA);
    assert.equal(fmtAge(v), NA);
  }
  assert.equal(shipTypeText(null), NA);
  assert.equal(shipTypeText(0), NA);
});

test('speed: m/s -> knots', () => {
  assert.equal(fmtKn(0), '0.0');
  assert.equal(fmtKn(1852 / 3600), '1.0');
  assert.equal(fmtKn(10), '19.4');
});

test('compass: rad -> [0, 360) deg (table)', () => {
  const cases = [
    [0, 0],
    [Math.PI / 2, 90],
    [Math.PI, 180],
    [-Math.PI / 2, 270],
    [2 * Math.PI, 0],
    [5 * Math.PI, 180],
    [-1e-9, 0],
    [(359.9 * Math.PI) / 180, 359.9],
  ];
  for (const [rad, deg] of cases) close(compassDeg(rad), deg, 1e-9, `compassDeg(${rad})`);
  assert.equal(fmtCompass(-Math.PI / 2), '270.0');
});

test('wrap to [-180, 180) (table)', () => {
  const cases = [
    [0, 0],
    [90, 90],
    [180, -180],
    [270, -90],
    [-190, 170],
    [540, -180],
    [359, -1],
    [-180, -180],
  ];
  for (const [d, w] of cases) close(wrapDeg180(d), w, 1e-9, `wrapDeg180(${d})`);
});

test('errors and headings at the edge: mm and signed degrees, number first', () => {
  assert.equal(fmtMm(-0.0053), '-5.3 mm');
  assert.equal(fmtDegSigned(-0.01), '-0.57°');
  assert.ok(Number.isFinite(parseFloat(fmtMm(0.1234))));
});

test('age and lengths', () => {
  assert.equal(fmtAge(3.21), '3.2 s');
  assert.equal(fmtAge(-1), '0.0 s');
  assert.equal(fmtAge(125), '2.1 min');
  assert.equal(fmtAge(7200), '2.0 h');
  assert.equal(fmtMetres(0), '0 m');
  assert.equal(fmtMetres(0.05), '5.0 cm');
  assert.equal(fmtMetres(2), '2.0 m');
  assert.equal(fmtMetres(2500), '2.50 km');
  assert.equal(fmtGrid(-7425, 5), '-7425 m');
  assert.equal(fmtGrid(0.2, 0.1), '0.2 m');
  assert.equal(fmtGrid(-2000, 2000), '-2 km');
  assert.equal(fmtGrid(1e-12, 0.5), '0.0 m');
});

test('latitude / longitude: degrees and decimal minutes', () => {
  assert.equal(fmtLatLon(63.45, true, 4), '63°27.0000′N');
  assert.equal(fmtLatLon(-0.5, true, 1), '00°30.0′S');
  assert.equal(fmtLatLon(10.38, false, 3), '010°22.800′E');
  assert.equal(fmtLatLon(-9.999999999, false, 2), '010°00.00′W'); // 59.99999' rounds up a degree
});

test('AIS ship types (ITU-R M.1371 table 53)', () => {
  assert.equal(shipTypeText(70), 'cargo (70)');
  assert.equal(shipTypeText(79), 'cargo (79)');
  assert.equal(shipTypeText(52), 'tug (52)');
  assert.equal(shipTypeText(35), 'military (35)');
  assert.equal(shipTypeText(15), 'type 15');
});

test('nice steps: 1-2-5 series and arc-minutes', () => {
  const cases = [
    [0.3, 0.5],
    [1, 1],
    [1.01, 2],
    [4, 5],
    [6, 10],
    [70, 100],
    [0.0012, 0.002],
  ];
  for (const [raw, step] of cases) close(niceStep(raw), step, 1e-12, `niceStep(${raw})`);
  close(niceMinutes(0.7), 1, 1e-12, 'niceMinutes(0.7)');
  close(niceMinutes(90), 120, 1e-12, 'niceMinutes(90)');
});

const forward = [
  // lat, lon (deg) -> N, E (m), GeographicLib
  [63.45, 10.38, 0.0, 0.0],
  [63.45009, 10.38002, 10.032189, 0.997822],
  [63.46, 10.4, 1114.844189, 997.476765],
  [63.5, 10.2, 5586.05409, -8964.742584],
  [63.0, 11.0, -50006.777234, 31416.537761],
  [64.2, 9.1, 84224.908831, -62179.394377],
];
const reverse = [
  // N, E (m) -> lat, lon (deg) of the sea-surface point, GeographicLib
  [0.0, 0.0, 63.45, 10.38],
  [1.0, -1.0, 63.4500089711, 10.3799799564],
  [1000.0, 2000.0, 63.4589655006, 10.4200997395],
  [-10000.0, 5000.0, 63.3602531847, 10.4799053991],
  [40000.0, -30000.0, 63.8075589125, 9.7710739006],
];

test('local NED frame: forward matches GeographicLib LocalCartesian to 1 mm', () => {
  const f = new LocalNed(63.45, 10.38);
  const out = new Float64Array(2);
  for (const [lat, lon, n, e] of forward) {
    f.toNed2d(lat, lon, out);
    close(out[0], n, 1e-3, `N of (${lat}, ${lon})`);
    close(out[1], e, 1e-3, `E of (${lat}, ${lon})`);
  }
});

test('local NED frame: sea-surface inverse matches GeographicLib to 1e-9 deg, and round-trips', () => {
  const f = new LocalNed(63.45, 10.38);
  const g = new Float64Array(2);
  const p = new Float64Array(2);
  for (const [n, e, lat, lon] of reverse) {
    f.toGeodetic2d(n, e, g);
    close(g[0], lat, 1e-9, `lat of (${n}, ${e})`);
    close(g[1], lon, 1e-9, `lon of (${n}, ${e})`);
    f.toNed2d(g[0], g[1], p);
    close(p[0], n, 1e-6, `round trip N of (${n}, ${e})`);
    close(p[1], e, 1e-6, `round trip E of (${n}, ${e})`);
  }
});
