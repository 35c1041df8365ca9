// Units and geodesy for the fleet console: the one place where the wire's SI units and radians
// become what an operator reads (knots, degrees, compass bearings, mm, degrees and minutes) and
// where the local NED plane meets latitude / longitude. No DOM: unit-tested under node
// (test/units.test.mjs).

// ---------------------------------------------------------------------------------------------
// units
export const RAD_TO_DEG = 180 / Math.PI;
export const DEG_TO_RAD = Math.PI / 180;
export const MPS_TO_KN = 3600 / 1852;
export const NA = 'n/a';

/** Angle in rad -> degrees in [0, 360) (compass / course), or NaN. */
export function compassDeg(rad) {
  let d = rad * RAD_TO_DEG;
  d %= 360;
  if (d < 0) d += 360;
  return d >= 359.95 ? 0 : d;
}
/** Degrees -> [-180, 180). */
export function wrapDeg180(deg) {
  let d = (deg + 180) % 360;
  if (d < 0) d += 360;
  return d - 180;
}
export const isNum = (v) => typeof v === 'number' && Number.isFinite(v);
export const fmtKn = (mps) => (isNum(mps) ? (mps * MPS_TO_KN).toFixed(1) : NA);
export const fmtCompass = (rad) => (isNum(rad) ? compassDeg(rad).toFixed(1) : NA);
export const fmtMm = (m) => (isNum(m) ? `${(m * 1000).toFixed(1)} mm` : NA);
export const fmtDegSigned = (rad) => (isNum(rad) ? `${(rad * RAD_TO_DEG).toFixed(2)}°` : NA);
export function fmtAge(s) {
  if (!isNum(s)) return NA;
  if (s < 0) s = 0;
  if (s < 60) return `${s.toFixed(1)} s`;
  if (s < 3600) return `${(s / 60).toFixed(1)} min`;
  return `${(s / 3600).toFixed(1)} h`;
}
export function fmtMetres(m) {
  const a = Math.abs(m);
  if (a === 0) return '0 m';
  if (a >= 10000) return `${(m / 1000).toFixed(1)} km`;
  if (a >= 1000) return `${(m / 1000).toFixed(2)} km`;
  if (a >= 10) return `${m.toFixed(0)} m`;
  if (a >= 1) return `${m.toFixed(1)} m`;
  if (a >= 0.1) return `${m.toFixed(2)} m`;
  return `${(m * 100).toFixed(1)} cm`;
}
/** A grid line's coordinate, m, with as many decimals as the grid step needs. */
export function fmtGrid(v, step) {
  if (Math.abs(v) < step * 1e-6) v = 0;
  if (step >= 1000)
    return `${(v / 1000).toFixed(Math.max(0, -Math.floor(Math.log10(step / 1000) + 1e-9)))} km`;
  return `${v.toFixed(Math.max(0, -Math.floor(Math.log10(step) + 1e-9)))} m`;
}
/** Latitude or longitude in degrees -> 63°25.8000′N (degrees, decimal minutes). */
export function fmtLatLon(deg, isLat, minuteDecimals) {
  if (!isNum(deg)) return NA;
  const hemi = isLat ? (deg >= 0 ? 'N' : 'S') : deg >= 0 ? 'E' : 'W';
  const a = Math.abs(deg);
  let d = Math.floor(a);
  let m = (a - d) * 60;
  if (Number(m.toFixed(minuteDecimals)) >= 60) {
    d += 1;
    m = 0;
  }
  const dd = isLat ? String(d).padStart(2, '0') : String(d).padStart(3, '0');
  const mm = m.toFixed(minuteDecimals).padStart(minuteDecimals > 0 ? 3 + minuteDecimals : 2, '0');
  return `${dd}°${mm}′${hemi}`;
}
export const SHIP_TYPES = [
  [20, 29, 'WIG'],
  [30, 30, 'fishing'],
  [31, 32, 'towing'],
  [33, 33, 'dredging'],
  [34, 34, 'diving'],
  [35, 35, 'military'],
  [36, 36, 'sailing'],
  [37, 37, 'pleasure'],
  [40, 49, 'high speed'],
  [50, 50, 'pilot'],
  [51, 51, 'SAR'],
  [52, 52, 'tug'],
  [53, 53, 'port tender'],
  [54, 54, 'anti-pollution'],
  [55, 55, 'law enforcement'],
  [58, 58, 'medical'],
  [59, 59, 'noncombatant'],
  [60, 69, 'passenger'],
  [70, 79, 'cargo'],
  [80, 89, 'tanker'],
  [90, 99, 'other'],
];
/** AIS ship and cargo type (ITU-R M.1371 table 53) -> text; 0 / null = not available. */
export function shipTypeText(t) {
  if (!isNum(t) || t <= 0) return NA;
  for (const [lo, hi, name] of SHIP_TYPES) if (t >= lo && t <= hi) return `${name} (${t})`;
  return `type ${t}`;
}

// ---------------------------------------------------------------------------------------------
// geodesy: WGS84 lat/lon <-> the local NED tangent plane of hello.origin, as the monitor's
// common/ais/local_ned_frame.h (GeographicLib LocalCartesian, sea-surface 2D view): used for
// the lat/lon graticule and the cursor readout only (vessel positions come in north_m/east_m).
export const WGS84_A = 6378137.0;
export const WGS84_F = 1 / 298.257223563;
export const WGS84_E2 = WGS84_F * (2 - WGS84_F);
export class LocalNed {
  constructor(latDeg, lonDeg) {
    this.set(latDeg, lonDeg);
  }
  set(latDeg, lonDeg) {
    this.lat0 = latDeg;
    this.lon0 = lonDeg;
    const phi = latDeg * DEG_TO_RAD;
    const lam = lonDeg * DEG_TO_RAD;
    this.sp = Math.sin(phi);
    this.cp = Math.cos(phi);
    this.sl = Math.sin(lam);
    this.cl = Math.cos(lam);
    const n = WGS84_A / Math.sqrt(1 - WGS84_E2 * this.sp * this.sp);
    this.x0 = n * this.cp * this.cl;
    this.y0 = n * this.cp * this.sl;
    this.z0 = n * (1 - WGS84_E2) * this.sp;
  }
  /** (lat, lon) deg on the ellipsoid -> out[0] = N, out[1] = E (m); D dropped. */
  toNed2d(latDeg, lonDeg, out) {
    const phi = latDeg * DEG_TO_RAD;
    const lam = lonDeg * DEG_TO_RAD;
    const sp = Math.sin(phi);
    const cp = Math.cos(phi);
    const n = WGS84_A / Math.sqrt(1 - WGS84_E2 * sp * sp);
    const dx = n * cp * Math.cos(lam) - this.x0;
    const dy = n * cp * Math.sin(lam) - this.y0;
    const dz = n * (1 - WGS84_E2) * sp - this.z0;
    out[1] = -this.sl * dx + this.cl * dy;
    out[0] = -this.sp * this.cl * dx - this.sp * this.sl * dy + this.cp * dz;
    return out;
  }
  /** (N, E) m -> out[0] = lat, out[1] = lon (deg) of the sea-surface point with that N, E. */
  toGeodetic2d(north, east, out) {
    let up = 0;
    for (let k = 0; k < 6; ++k) {
      // as local_ned_frame.cc: up <- up - h(up)
      // ENU -> ECEF
      const x = this.x0 - this.sl * east - this.sp * this.cl * north + this.cp * this.cl * up;
      const y = this.y0 + this.cl * east - this.sp * this.sl * north + this.cp * this.sl * up;
      const z = this.z0 + this.cp * north + this.sp * up;
      const p = Math.hypot(x, y);
      let phi = Math.atan2(z, p * (1 - WGS84_E2));
      let h = 0;
      for (let i = 0; i < 5; ++i) {
        const s = Math.sin(phi);
        const nn = WGS84_A / Math.sqrt(1 - WGS84_E2 * s * s);
        h = p / Math.cos(phi) - nn;
        phi = Math.atan2(z, p * (1 - (WGS84_E2 * nn) / (nn + h)));
      }
      out[0] = phi * RAD_TO_DEG;
      out[1] = Math.atan2(y, x) * RAD_TO_DEG;
      if (Math.abs(h) <= 1e-10) break;
      up -= h;
    }
    return out;
  }
}

// nice steps for grids and scale bars
export const NICE = [1, 2, 5];

export function niceStep(raw) {
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const k of NICE) if (k * p >= raw) return k * p;
  return 10 * p;
}

/** A nice graticule step in arc-minutes: 1-2-5 below a degree, whole degrees above. */
export function niceMinutes(raw) {
  return raw >= 60 ? 60 * niceStep(raw / 60) : niceStep(raw);
}
