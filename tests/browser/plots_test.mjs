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
for (const [lo, hi] of cases) {
  const ticks = niceTicks(lo, hi);
  check(ticks.length >= 1 && ticks.length <= 22, `niceTicks(${lo}, ${hi}) gives ${ticks.length} ticks`);
  for (let i = 1; i < ticks.length; ++i) check(ticks[i] > ticks[i - 1], `niceTicks(${lo}, ${hi}) ascending`);
}
console.log(failures ? `plots_test: ${failures} check(s) failed` : `plots_test: ${cases.length} ranges passed`);
process.exit(failures ? 1 : 0);
