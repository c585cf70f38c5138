// report.html in a real browser: Debian's chromium, headless, driven by
// playwright-core (web/node_modules). Plans a small generated part with the
// coverpath CLI, opens its report and checks that
//   - the page loads with no console errors and fetches nothing but itself;
//   - the 3D canvas is not blank (variance of its pixels);
//   - every layer has its toggle, and each toggle switches its layer;
//   - the robot, posed by the viewer's own forward kinematics along the
//     trajectory, puts the nozzle tip where the planner put it at every dwell;
//   - play / pause and the time slider drive the animation;
//   - with two setups, the chooser shows each one's part pose and trajectory;
// and does the same load / error / chart checks on a `bench table1` report,
// and checks a `coverpath batch` index.html: links, thumbnails, sorting.
//
//   node report_test.mjs --coverpath BIN --work DIR
// Exit 0: passed; 1: failed; 77: skipped (no chromium or playwright-core,
// outside CI — in CI, where scripts/install-deps installs both, it fails).

import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, rmSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const args = Object.fromEntries(process.argv.slice(2).reduce((pairs, a, i, all) => (a.startsWith('--') ? [...pairs, [a.slice(2), all[i + 1]]] : pairs), []));
const chromiumPath = process.env.COVERPATH_CHROMIUM || '/usr/bin/chromium';
const playwrightPath = resolve(here, '../../web/node_modules/playwright-core/index.mjs');

function skipOrFail(reason) {
  if (process.env.CI) {
    console.error(`report_test: ${reason} (CI must have it: scripts/install-deps installs it)`);
    process.exit(1);
  }
  console.log(`report_test: skipped: ${reason}; run scripts/install-deps`);
  process.exit(77);
}

if (!args.coverpath || !args.work) {
  console.error('usage: node report_test.mjs --coverpath BIN --work DIR');
  process.exit(2);
}
if (Number(process.versions.node.split('.')[0]) < 20) skipOrFail(`node ${process.version} is older than playwright-core 1.66 needs (20)`);
if (!existsSync(chromiumPath)) skipOrFail(`no chromium at ${chromiumPath}`);
if (!existsSync(playwrightPath)) skipOrFail(`no playwright-core at ${playwrightPath}`);
const { chromium } = await import(pathToFileURL(playwrightPath).href);

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures += 1;
}

// An icosphere (radius r, centre c, scaled along z) as a Wavefront OBJ in metres.
function icosphereObj(radius, subdivisions, zScale = 1) {
  const t = (1 + Math.sqrt(5)) / 2;
  let vertices = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
    [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]];
  let faces = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6],
    [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]];
  const unit = (v) => { const n = Math.hypot(...v); return v.map((x) => x / n); };
  vertices = vertices.map(unit);
  for (let s = 0; s < subdivisions; ++s) {
    const midpoints = new Map();
    const mid = (a, b) => {
      const key = a < b ? `${a},${b}` : `${b},${a}`;
      if (!midpoints.has(key)) {
        vertices.push(unit(vertices[a].map((x, k) => (x + vertices[b][k]) / 2)));
        midpoints.set(key, vertices.length - 1);
      }
      return midpoints.get(key);
    };
    faces = faces.flatMap(([a, b, c]) => {
      const ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      return [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]];
    });
  }
  const lines = vertices.map(([x, y, z]) => `v ${(radius * x).toFixed(7)} ${(radius * y).toFixed(7)} ${(radius * z * zScale).toFixed(7)}`);
  return `${lines.join('\n')}\n${faces.map(([a, b, c]) => `f ${a + 1} ${b + 1} ${c + 1}`).join('\n')}\n`;
}

function coverpath(...cliArgs) {
  execFileSync(args.coverpath, cliArgs, { stdio: ['ignore', 'ignore', 'inherit'] });
}

const work = resolve(args.work);
rmSync(work, { recursive: true, force: true });
mkdirSync(work, { recursive: true });
const ball = join(work, 'ball.obj'), egg = join(work, 'egg.obj');
writeFileSync(ball, icosphereObj(0.03, 3));
writeFileSync(egg, icosphereObj(0.025, 3, 1.6));
coverpath('plan', ball, '--units', 'm', '-o', join(work, 'plan'), '-q');
// Two setups: as placed, and turned upside down 3 cm further out.
writeFileSync(join(work, 'two_setups.yaml'), 'setups:\n  - {rpy: [0, 0, 0]}\n  - {rpy: [3.141592653589793, 0, 0], offset: [0.03, 0, 0]}\n');
coverpath('plan', ball, '--units', 'm', '--cell', join(work, 'two_setups.yaml'), '-o', join(work, 'setups'), '-q');
coverpath('segment', ball, '--units', 'm', '-o', join(work, 'segment'), '-q');
coverpath('view', ball, '--units', 'm', '--no-jet-visibility', '-o', join(work, 'view'), '-q');
coverpath('bench', 'table1', ball, egg, '--units', 'm', '-o', join(work, 'table1'), '-q');
// A batch of the two parts and a broken file: its index.html.
mkdirSync(join(work, 'plate'), { recursive: true });
writeFileSync(join(work, 'plate', 'ball.obj'), icosphereObj(0.03, 3));
writeFileSync(join(work, 'plate', 'egg.obj'), icosphereObj(0.025, 3, 1.6));
writeFileSync(join(work, 'plate', 'broken.stl'), 'solid broken\n facet normal 0 0 1\n');
try {
  execFileSync(args.coverpath, ['-q', 'batch', join(work, 'plate'), '-o', join(work, 'batch'), '--part-memory-gb', '0'], { stdio: ['ignore', 'ignore', 'inherit'] });
} catch (e) {
  check(e.status === 26, `batch with a broken part exits 26 (parts not planned), got ${e.status}`);
}

const browser = await chromium.launch({
  executablePath: chromiumPath,
  // Software WebGL (SwiftShader); no sandbox as root; no background traffic.
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync', '--disable-quic'],
});

// Opens a report and watches everything it logs and requests.
async function open(file) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  const errors = [], requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('request', (r) => requests.push(r.url()));
  const url = pathToFileURL(file).href;
  await page.goto(url);
  await page.waitForFunction(() => window.coverpath && window.coverpath.ready, null, { timeout: 60000 });
  return { page, errors, requests, url };
}

try {
  // The plan's report.
  const { page, errors, requests, url } = await open(join(work, 'plan', 'report.html'));
  const layers = await page.evaluate(() => window.coverpath.layers());
  const expected = ['part', 'clusters', 'unreached', 'uncovered', 'unplanned', 'uncleaned', 'unblowable', 'generators', 'path', 'rays-clear', 'rays-corrected',
    'rays-occluded', 'rays-unrecoverable', 'cell', 'robot', 'tcp-path'];
  for (const name of expected) {
    check(layers.includes(name), `layer ${name} exists`);
    check(await page.locator(`input[data-layer="${name}"]`).count() === 1, `layer ${name} has its toggle`);
  }
  const stats = await page.evaluate(() => window.coverpath.pixelStats());
  check(stats.width > 100 && stats.height > 100, `canvas is ${stats.width} × ${stats.height}`);
  check(stats.variance > 50, `canvas is not blank (luminance variance ${stats.variance.toFixed(1)}, mean ${stats.mean.toFixed(1)})`);

  for (const name of expected) {
    const toggle = page.locator(`input[data-layer="${name}"]`);
    const before = await toggle.isChecked();
    const visibleBefore = await page.evaluate((n) => window.coverpath.objectVisible(n), name);
    const pixelsBefore = await page.evaluate(() => window.coverpath.pixelStats());
    await toggle.click();
    const after = await page.evaluate((n) => window.coverpath.layerOn(n), name);
    const visibleAfter = await page.evaluate((n) => window.coverpath.objectVisible(n), name);
    const pixelsAfter = await page.evaluate(() => window.coverpath.pixelStats());
    check(after === !before, `toggle ${name} switches the layer (${before} → ${after})`);
    if (visibleBefore !== null) check(visibleAfter === !visibleBefore, `toggle ${name} shows / hides its objects`);
    if (name === 'part' || name === 'clusters') {
      check(pixelsAfter.mean !== pixelsBefore.mean, `toggle ${name} changes the picture (${pixelsBefore.mean.toFixed(2)} → ${pixelsAfter.mean.toFixed(2)})`);
    }
    await toggle.click();
    check(await page.evaluate((n) => window.coverpath.layerOn(n), name) === before, `toggle ${name} switches back`);
  }

  // The viewer's FK along the trajectory against the planner's TCP poses.
  const dwells = await page.evaluate(() => window.coverpath.dwells());
  check(dwells.length > 0, `${dwells.length} dwells in the trajectory`);
  let worst = 0;
  for (const d of dwells) {
    const tcp = await page.evaluate((t) => window.coverpath.tcpAt(t), d.start_s + d.duration_s / 2);
    worst = Math.max(worst, Math.hypot(tcp[0] - d.tcp[0], tcp[1] - d.tcp[1], tcp[2] - d.tcp[2]));
  }
  check(worst < 1e-6, `nozzle tip at every dwell where the planner put it (worst ${worst.toExponential(2)} m)`);
  // The part placed by the page's part_pose: each kept viewpoint's tip lands
  // on the planner's TCP.
  let worstPose = 0;
  for (const d of dwells) {
    const tip = await page.evaluate((c) => window.coverpath.tipInWorld(c), d.cluster);
    worstPose = Math.max(worstPose, Math.hypot(tip[0] - d.tcp[0], tip[1] - d.tcp[1], tip[2] - d.tcp[2]));
  }
  check(worstPose < 1e-5, `the part is placed where the planner placed it (worst tip offset ${worstPose.toExponential(2)} m, float32 data)`);

  // Animation controls, at real time (no wrap-around within the wait).
  await page.selectOption('#speed', '1');
  await page.click('#play');
  await page.waitForTimeout(600);
  const t1 = await page.evaluate(() => window.coverpath.time());
  check(t1 > 0, `play advances the time (t = ${t1.toFixed(2)} s)`);
  await page.click('#play');
  const t2 = await page.evaluate(() => window.coverpath.time());
  await page.waitForTimeout(300);
  check(await page.evaluate(() => window.coverpath.time()) === t2, 'pause stops it');
  const target = dwells[Math.floor(dwells.length / 2)];
  const at = Number((target.start_s + target.duration_s / 2).toFixed(2));
  await page.locator('#time').fill(String(at));
  check(Math.abs(await page.evaluate(() => window.coverpath.time()) - at) < 1e-9, `the slider sets the time (${at} s)`);
  const label = await page.locator('#time-label').textContent();
  check(label.startsWith(`t = ${at.toFixed(2)} s`) && label.includes(`viewpoint ${target.cluster}`), `the time label follows (${label})`);
  await page.click('#fit-cell');
  const cellView = await page.evaluate(() => window.coverpath.pixelStats());
  check(cellView.variance > 50, 'the cell view is not blank');
  await page.locator('input[data-layer="robot"]').click();
  const noRobot = await page.evaluate(() => window.coverpath.pixelStats());
  check(noRobot.mean !== cellView.mean, `in the cell view, toggle robot changes the picture (${cellView.mean.toFixed(2)} → ${noRobot.mean.toFixed(2)})`);
  await page.locator('input[data-layer="robot"]').click();
  await page.click('#fit-part');
  const box = await page.locator('#viewer canvas').boundingBox();
  await page.mouse.click(box.x + box.width / 2, box.y + box.height / 2);
  const picked = await page.locator('#pick').textContent();
  check(/cluster\d+/.test(picked) && /viewpoint(clear|corrected|occluded|unrecoverable)/.test(picked), `clicking the part inspects its cluster (${picked.slice(0, 60)}…)`);
  check(await page.locator('#metrics table tr').count() > 10, 'the metrics table is filled');
  check(await page.locator('#plots svg.chart').count() === 2, 'energy and cluster-area plots are drawn');
  check(await page.locator('#timings svg.chart').count() === 1, 'the stage timings are drawn');
  await page.locator('#scene').screenshot({ path: join(work, 'plan', 'report.png') });
  check(requests.every((r) => r === url), `the page fetched nothing but itself (${requests.length} request(s))`);
  check(errors.length === 0, `no errors logged${errors.length ? ': ' + errors.join(' | ') : ''}`);

  // Several setups: a chooser, the part drawn in each pose, and each setup's
  // trajectory putting the tip where the planner put it with the part in that pose.
  {
    const r = await open(join(work, 'setups', 'report.html'));
    check(await r.page.evaluate(() => window.coverpath.setups()) === 2, 'the setups page knows its two setups');
    check(await r.page.locator('#setup option').count() === 2, 'the setup chooser lists both');
    const pose0 = await r.page.evaluate(() => window.coverpath.partPose());
    for (const k of [0, 1]) {
      await r.page.selectOption('#setup', String(k));
      check(await r.page.evaluate(() => window.coverpath.setup()) === k, `setup ${k + 1} is shown when chosen`);
      const ds = await r.page.evaluate(() => window.coverpath.dwells());
      let worstTip = 0, worstPart = 0;
      for (const d of ds) {
        const tcp = await r.page.evaluate((t) => window.coverpath.tcpAt(t), d.start_s + d.duration_s / 2);
        worstTip = Math.max(worstTip, Math.hypot(tcp[0] - d.tcp[0], tcp[1] - d.tcp[1], tcp[2] - d.tcp[2]));
        const tip = await r.page.evaluate((c) => window.coverpath.tipInWorld(c), d.cluster);
        worstPart = Math.max(worstPart, Math.hypot(tip[0] - d.tcp[0], tip[1] - d.tcp[1], tip[2] - d.tcp[2]));
      }
      check(ds.length > 0 && worstTip < 1e-6 && worstPart < 1e-5,
        `setup ${k + 1}: ${ds.length} dwells, tip and part where the planner put them (${worstTip.toExponential(2)}, ${worstPart.toExponential(2)} m)`);
      check((await r.page.locator('#setup-instruction').textContent()).startsWith(`Setup ${k + 1}:`), `setup ${k + 1}'s instruction is shown`);
      const holder = await r.page.evaluate(() => window.coverpath.holder());
      const pose = await r.page.evaluate(() => window.coverpath.partPose());
      check(holder !== null && Math.hypot(holder[0] - pose[12], holder[1] - pose[13]) < 1e-6,
        `setup ${k + 1}: the holder stands under the part (${holder ? holder.map((x) => x.toFixed(3)).join(', ') : 'none'})`);
    }
    const pose1 = await r.page.evaluate(() => window.coverpath.partPose());
    check(pose0.some((x, i) => Math.abs(x - pose1[i]) > 1e-6), 'the part is drawn turned in the second setup');
    check(r.errors.length === 0, `setups page: no errors logged${r.errors.length ? ': ' + r.errors.join(' | ') : ''}`);
    await r.page.close();
  }

  // Pages of runs without some stages: they load, clean, with the layers they can have.
  for (const [run, layers, absent] of [['segment', ['part', 'clusters', 'unreached', 'generators'], ['path', 'robot', 'uncovered']],
    ['view', ['part', 'clusters', 'generators', 'unplanned', 'unblowable', 'rays-clear', 'rays-corrected', 'rays-occluded'], ['robot', 'uncleaned', 'rays-unrecoverable', 'path']]]) {
    const r = await open(join(work, run, 'report.html'));
    const have = await r.page.evaluate(() => window.coverpath.layers());
    check(layers.every((l) => have.includes(l)) && absent.every((l) => !have.includes(l)), `${run} page: layers ${have.join(', ')}`);
    check((await r.page.evaluate(() => window.coverpath.pixelStats())).variance > 50, `${run} page: canvas is not blank`);
    check(await r.page.locator('#animation').count() === 0, `${run} page: no robot controls`);
    if (run === 'view') check(!(await r.page.locator('#metrics').textContent()).includes('Jet visibility'), 'view page without jet visibility shows none');
    check(r.requests.every((u) => u === r.url), `${run} page fetched nothing but itself`);
    check(r.errors.length === 0, `${run} page: no errors logged${r.errors.length ? ': ' + r.errors.join(' | ') : ''}`);
    await r.page.close();
  }

  // The Table I report.
  const t = await open(join(work, 'table1', 'report.html'));
  check(await t.page.locator('#table1 tbody tr').count() === 2, 'Table I has a row per mesh');
  check(await t.page.locator('#table1 svg.chart').count() === 4, 'Fig. 3 and Fig. 4 plots are drawn (1 + 1 + 2)');
  check(await t.page.locator('#table1 svg.chart path.series').count() >= 2 * 4, 'every CCVT energy has its curve');
  check(t.requests.every((r) => r === t.url), 'the Table I page fetched nothing but itself');
  check(t.errors.length === 0, `no errors logged on the Table I page${t.errors.length ? ': ' + t.errors.join(' | ') : ''}`);

  // The batch's index: it loads clean, fetches nothing, every link resolves,
  // every thumbnail decodes, and a click on a column sorts the rows.
  const indexFile = join(work, 'batch', 'index.html');
  const b = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  const bErrors = [], bRequests = [];
  b.on('console', (m) => { if (m.type() === 'error') bErrors.push(m.text()); });
  b.on('pageerror', (e) => bErrors.push(e.message));
  b.on('request', (r) => { if (!r.url().startsWith('data:')) bRequests.push(r.url()); });
  await b.goto(pathToFileURL(indexFile).href);
  check(await b.locator('#parts tbody tr').count() === 3, 'the batch index has a row per part');
  const hrefs = await b.evaluate(() => Array.from(document.querySelectorAll('a[href]'), (a) => a.getAttribute('href')));
  check(hrefs.length >= 5, `the batch index links the reports and logs (${hrefs.length} links)`);
  const broken = hrefs.filter((h) => !existsSync(join(work, 'batch', h)));
  check(broken.length === 0, `every link of the batch index resolves${broken.length ? ': missing ' + broken.join(', ') : ''}`);
  const images = await b.evaluate(() => Array.from(document.images, (i) => [i.complete, i.naturalWidth]));
  check(images.length === 2 && images.every(([done, w]) => done && w === 160), `the two planned parts' thumbnails decode (${JSON.stringify(images)})`);
  const statusOf = async () => b.evaluate(() => Array.from(document.querySelectorAll('#parts tbody tr'), (r) => r.cells[0].dataset.value));
  const column = (title) => b.locator('#parts th', { hasText: title }).first();
  await column('delivered %').click();
  const delivered = await b.evaluate(() => {
    const col = Array.from(document.querySelectorAll('#parts th')).findIndex((th) => th.textContent.startsWith('delivered %'));
    return Array.from(document.querySelectorAll('#parts tbody tr'), (r) => r.cells[col].dataset.value);
  });
  const numbers = delivered.filter((v) => v !== '').map(Number);
  check(numbers.length === 2 && numbers[0] <= numbers[1] && delivered[2] === '', `sorted by delivered coverage, ascending, the refused part last (${delivered.join(' | ')})`);
  await column('part').click();
  const ascending = await statusOf();
  await column('part').click();
  const descending = await statusOf();
  check(ascending.join() === 'ball,broken,egg' && descending.join() === 'egg,broken,ball', `sorted by name both ways (${ascending.join()} / ${descending.join()})`);
  check(bRequests.every((u) => u === pathToFileURL(indexFile).href), `the batch index fetched nothing but itself${bRequests.length > 1 ? ': ' + bRequests.join(' ') : ''}`);
  check(bErrors.length === 0, `no errors logged on the batch index${bErrors.length ? ': ' + bErrors.join(' | ') : ''}`);
  await b.close();
} finally {
  await browser.close();
}

// Without WebGL the page still shows its figures and says why the view is missing.
const noGl = await chromium.launch({
  executablePath: chromiumPath,
  args: ['--no-sandbox', '--disable-gpu', '--disable-3d-apis', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--disable-quic'],
});
try {
  const page = await noGl.newPage();
  const thrown = [];
  page.on('pageerror', (e) => thrown.push(e.message));
  await page.goto(pathToFileURL(join(work, 'plan', 'report.html')).href);
  await page.waitForFunction(() => window.coverpath && window.coverpath.ready, null, { timeout: 60000 });
  check((await page.locator('#scene .warning').textContent()).includes('WebGL'), 'without WebGL the page says the 3D view could not start');
  check(await page.locator('#metrics table tr').count() > 10, 'without WebGL the metrics still show');
  check(thrown.length === 0, `without WebGL nothing is thrown${thrown.length ? ': ' + thrown.join(' | ') : ''}`);
} finally {
  await noGl.close();
}

console.log(failures ? `report_test: ${failures} check(s) failed` : 'report_test: all checks passed');
process.exit(failures ? 1 : 0);
