// web/src/plots.js's tick rule, in node (no browser): ticks are ascending,
// evenly spaced, inside the range (to rounding), few, and found for any span,
// also spans below the values' precision (which once looped for ever).
import { niceTicks } from '../../web/src/plots.js';

let failures = 0;
function check(ok, what) {
  if (!ok) { console.log(`FAIL ${what}`); failures += 1; }
}

const cases = [[0, 1], [0.9999999999999999, 1], [1, 1], [0, 0], [-3, 7], [1e-9, 3e-9], [0.8123, 0.8123000000000002],
  [123456.7, 123456.70000000001], [-1e6, -1e6 + 1e-7], [2.5e-4, 0.0031]];
let seed = 7;
const random = () => ((seed = (seed * 16807) % 2147483647) / 2147483647);
for (let i = 0; i < 2000; ++i) {
  const a = (random() - 0.5) * Math.pow(10, Math.floor(random() * 12) - 6);
  const ulps = Math.floor(random() * 4);
  let b = a;
  for (let k = 0; k < ulps; ++k) b = b + Math.abs(b) * Number.EPSILON;
  cases.push(random() < 0.5 ? [a, b] : [a, a + Math.abs(a) * random()]);
}
// A step is 1, 2 or 5 times a power of ten (to the 12 digits ticks keep).
function nice(step) {
  const mantissa = step / Math.pow(10, Math.floor(Math.log10(step)));
  return [1, 2, 5, 10].some((m) => Math.abs(mantissa - m) <= 1e-9 * m);
}
for (const [lo, hi] of cases) {
  const what = `niceTicks(${lo}, ${hi})`;
  const ticks = niceTicks(lo, hi);
  check(ticks.length >= 1 && ticks.length <= 22, `${what} gives ${ticks.length} ticks`);
  for (let i = 1; i < ticks.length; ++i) check(ticks[i] > ticks[i - 1], `${what} ascending`);
  const magnitude = Math.max(Math.abs(lo), Math.abs(hi), ...ticks.map(Math.abs));
  const rounding = 1e-11 * magnitude;  // ticks are kept to 12 significant digits
  // Evenly spaced by a nice step.
  if (ticks.length >= 2) {
    const step = ticks[1] - ticks[0];
    check(nice(step) || step <= 4 * rounding, `${what}: step ${step} is not 1, 2 or 5 × 10^k`);
    for (let i = 2; i < ticks.length; ++i) {
      const d = ticks[i] - ticks[i - 1];
      check(Math.abs(d - step) <= 2 * rounding + 1e-9 * step, `${what}: gap ${d} after tick ${i - 1}, not ${step}`);
    }
  }
  // Inside the range. A span the values cannot resolve is widened upwards
  // from lo (by 10 % of |lo|, or 1 at 0), so its ticks may run up to there.
  const resolved = hi - lo > 1e-9 * Math.max(Math.abs(lo), Math.abs(hi));
  const top = resolved ? hi : lo + Math.max(Math.abs(lo) * 0.1, lo === 0 ? 1 : 0, 1e-12);
  const slack = rounding + (ticks.length >= 2 ? 1e-9 * (ticks[1] - ticks[0]) : 0);
  for (const t of ticks) check(t >= lo - slack && t <= top + slack, `${what}: tick ${t} outside [${lo}, ${top}]`);
  // A span the values resolve gets at least two ticks (the step is at most
  // 2.5 × span / 5).
  if (resolved) check(ticks.length >= 2, `${what}: ${ticks.length} tick(s) for a resolved span`);
}
console.log(failures ? `plots_test: ${failures} check(s) failed` : `plots_test: ${cases.length} ranges passed`);
process.exit(failures ? 1 : 0);
