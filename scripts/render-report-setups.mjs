// Pictures of a report.html with several setups: for each setup, the cell
// framed, the arm half-way through that setup's trajectory, the part drawn in
// that setup's pose. Uses Debian's chromium and web/node_modules/playwright-core
// (scripts/install-deps installs both).
//
//   node scripts/render-report-setups.mjs REPORT.html OUT_PREFIX
// writes OUT_PREFIX-1.png, OUT_PREFIX-2.png, …
import { dirname, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const [report, prefix] = process.argv.slice(2);
if (!report || !prefix) {
  console.error('usage: node scripts/render-report-setups.mjs REPORT.html OUT_PREFIX');
  process.exit(2);
}
const here = dirname(fileURLToPath(import.meta.url));
const { chromium } = await import(pathToFileURL(resolve(here, '../web/node_modules/playwright-core/index.mjs')).href);
const browser = await chromium.launch({
  executablePath: process.env.COVERPATH_CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--no-first-run'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1100, height: 800 } });
  await page.goto(pathToFileURL(resolve(report)).href);
  await page.waitForFunction(() => window.coverpath && window.coverpath.ready, null, { timeout: 120000 });
  const setups = await page.evaluate(() => window.coverpath.setups());
  if (setups < 1) throw new Error(`${report} has no setups (plan with setups in the cell)`);
  // The part and the arm only: clusters, no rays, generators or tour.
  for (const layer of ['rays-clear', 'rays-corrected', 'rays-occluded', 'rays-unrecoverable', 'generators', 'path']) {
    await page.evaluate((l) => window.coverpath.setLayer(l, false), layer);
  }
  for (let k = 0; k < setups; ++k) {
    await page.evaluate((s) => window.coverpath.setSetup(s), k);
    const dwells = await page.evaluate(() => window.coverpath.dwells());
    const d = dwells[Math.floor(dwells.length / 2)];
    await page.evaluate((t) => window.coverpath.setTime(t), d.start_s + d.duration_s / 2);
    await page.click('#fit-cell');
    await page.locator('#viewer').screenshot({ path: `${prefix}-${k + 1}.png` });
    console.log(`${prefix}-${k + 1}.png: setup ${k + 1}, viewpoint ${d.cluster}`);
  }
} finally {
  await browser.close();
}
