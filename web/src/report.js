// report.html: the page around the data block. A plan report shows the 3D
// view, the metrics, the stage timings and the segmentation's plots; a
// Table I report (coverpath bench table1) shows the table and Fig. 3 / 4.

import { readData, decode } from './data.js';
import { barChart, histogram, lineChart } from './plots.js';
import { Viewer, kStatusNames } from './viewer.js';

const kMethods = ['bl', 'bl3', 'l1', 'l2', 'l1n', 'l2n'];
const kCcvtMethods = ['l1', 'l2', 'l1n', 'l2n'];

function h(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'text') node.textContent = v;
    else if (k.startsWith('on')) node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v);
  }
  for (const c of children) if (c !== null && c !== undefined) node.append(c);
  return node;
}

function fmt(v, digits = 3) {
  if (v === undefined || v === null) return '–';
  if (typeof v !== 'number') return String(v);
  if (Number.isInteger(v)) return v.toLocaleString('en-US');
  return Number(v.toPrecision(digits)).toLocaleString('en-US', { maximumFractionDigits: 6 });
}

function table(headers, rows, className = '') {
  return h('table', { class: className },
    h('thead', {}, h('tr', {}, ...headers.map((x) => h('th', { text: x })))),
    h('tbody', {}, ...rows.map((r) => h('tr', {}, ...r.map((x, i) => h(i ? 'td' : 'th', { text: x }))))));
}

function section(id, title, ...children) {
  return h('section', { id }, h('h2', { text: title }), ...children);
}

function metricsSection(report) {
  const m = report.metrics || {};
  const rows = [];
  const add = (label, value, unit = '', note = '') => { if (value !== undefined) rows.push([label, `${fmt(value)}${unit}`, note]); };
  add('Coverage', m.coverage_pct, ' %', 'area within r_c of ≥ 1 generator (geodesic)');
  add('Overlap', m.overlap_pct, ' %', 'area within r_c of ≥ 2 generators');
  add('Planned coverage', m.planned_coverage_pct, ' %', 'area a planned viewpoint blows: within r_c, normal within θ₀ of the jet, jet clear');
  add('Unblowable', m.unblowable_pct, ' %', 'area no nozzle pose can blow: every jet within θ₀ of the normal blocked at the standoff');
  add('Delivered coverage', m.delivered_coverage_pct, ' %', 'the same, for the viewpoints the program executes with the rays it uses');
  add('Delivered overlap', m.delivered_overlap_pct, ' %', 'area two or more executed viewpoints blow');
  add('Coverage (faces)', m.coverage_faces_pct, ' %', 'the same by face count');
  add('Overlap (faces)', m.overlap_faces_pct, ' %');
  add('RSD', m.rsd_pct, ' %', 'SD of cluster areas / π r_c²');
  add('F_unreach', m.f_unreach_pct, ' %', 'faces more than θ₀ from their generator\u2019s normal');
  add('F_unreach (area)', m.f_unreach_area_pct, ' %');
  add('Viewpoints', m.viewpoints);
  add('Tour length', m.tour_length_m, ' m');
  add('Tour gap', m.tour_gap_pct, ' %', 'above the tour\u2019s lower bound');
  if (m.jet_visibility_mean !== undefined) {
    rows.push(['Jet visibility mean / worst', `${fmt(100 * m.jet_visibility_mean)} % / ${fmt(100 * m.jet_visibility_min)} %`, 'share of a cluster the nozzle tip sees']);
  }
  if (report.view) {
    rows.push(['Viewpoints clear / corrected / occluded', `${report.view.clear} / ${report.view.corrected} / ${report.view.occluded}`, 'self-occlusion of the planned rays']);
  }
  if (report.robot) {
    const r = report.robot;
    rows.push(['Robot reachable / corrected / unrecoverable', `${m.robot_reachable} / ${m.robot_corrected} / ${m.robot_unrecoverable}`, 'Algorithm 2']);
    add('Execution time', m.execution_s, ' s', r.setups ? 'every setup\u2019s trajectory, dwells included' : 'the trajectory, dwells included');
    if (r.setups) {
      const choice = r.setup_choice;
      rows.push(['Setups', String(r.setups.length), choice ? `of ${choice.candidates.length} weighed; they reach ${choice.reached} of the ${choice.reachable_by_any} viewpoints any pose reaches` : 'as the cell lists them']);
      r.setups.forEach((s, k) => rows.push([`Setup ${k + 1}`, `${s.kept_viewpoints} viewpoints, ${fmt(s.execution_s)} s`, s.instruction]));
    }
    if (r.planning_seconds) add('Robot planning time', r.planning_seconds.total, ' s');
  }
  return section('metrics', 'Metrics', table(['', 'value', ''], rows, 'metrics'));
}

function timingsSection(report) {
  const t = report.timings_s || {};
  const stages = Object.keys(t).filter((k) => k !== 'total');
  const box = h('div', { class: 'charts' });
  const sec = section('timings', 'Stage timings',
    table(['stage', 'seconds'], [...stages.map((k) => [k, fmt(t[k])]), ['total', fmt(t.total)]], 'timings'), box);
  if (stages.length) barChart(box, { title: 'Wall time per stage (s)', groups: stages.map((k) => ({ label: k.replace('_', ' '), values: [t[k]] })), seriesNames: ['s'] });
  return sec;
}

function segmentationPlots(data) {
  const p = data.plots;
  if (!p) return null;
  const box = h('div', { class: 'charts' });
  const sec = section('plots', 'Segmentation', box);
  if (p.energy_history && p.energy_history.length) {
    lineChart(box, {
      title: 'Energy per iteration (cf. the paper\u2019s Fig. 4)', xLabel: 'iteration', yLabel: 'E',
      series: [{ name: p.metric, values: p.energy_history, marker: p.best_iteration }],
    });
  }
  if (p.cluster_areas) {
    const areas = Array.from(decode(p.cluster_areas)).map((a) => a / p.sigma_e);
    histogram(box, {
      title: `Cluster areas / σe (SD ${fmt(p.area_sd_m2 / p.sigma_e * 100)} % of σe; cf. Fig. 3)`,
      xLabel: 'cluster area / (π r_c²)', values: areas, markers: [{ at: 1, label: 'σe' }],
    });
  }
  return sec;
}

function notesSection(report) {
  const notes = [...((report.input || {}).notes || [])];
  for (const stage of ['segment', 'tour', 'robot']) notes.push(...((report[stage] || {}).warnings || []).map((w) => `${stage}: ${w}`));
  const data = window.coverpath.data;
  if (data && data.mesh_left_out) notes.push(`3D view left out: ${data.mesh_left_out}`);
  if (!notes.length) return null;
  return section('notes', 'Notes', h('ul', {}, ...notes.map((n) => h('li', { text: n }))));
}

function viewerSection(data, state) {
  const canvasBox = h('div', { id: 'viewer' });
  const panel = h('div', { id: 'panel' });
  const sec = section('scene', '3D view', h('div', { class: 'scene' }, canvasBox, panel));
  document.getElementById('content').append(sec);  // sized before the renderer starts
  const viewer = new Viewer(canvasBox, data);
  state.viewer = viewer;
  const layerBox = h('fieldset', { id: 'layers' }, h('legend', { text: 'Layers' }));
  for (const layer of viewer.layers.values()) {
    const input = h('input', { type: 'checkbox', 'data-layer': layer.name, id: `layer-${layer.name}` });
    input.checked = layer.on;
    input.addEventListener('change', () => viewer.setLayer(layer.name, input.checked));
    const swatch = layer.swatch ? h('span', { class: 'swatch', style: `background:${layer.swatch}` }) : null;
    layerBox.append(h('label', { for: `layer-${layer.name}` }, input, swatch, ` ${layer.label}`));
  }
  panel.append(layerBox);
  panel.append(h('div', { class: 'buttons' },
    h('button', { type: 'button', id: 'fit-part', text: 'Frame the part', onclick: () => viewer.fit('part') }),
    viewer.robot ? h('button', { type: 'button', id: 'fit-cell', text: 'Frame the cell', onclick: () => viewer.fit('cell') }) : null));
  if (viewer.robot) panel.append(animationControls(viewer, state));
  const pick = h('div', { id: 'pick', class: 'hint', text: 'Click the part to inspect a cluster and its viewpoint.' });
  panel.append(pick);
  viewer.enablePicking((selection) => showPick(pick, data, selection));
  const frame = viewer.robot ? 'the robot base frame' : 'the part\u2019s frame';
  panel.append(h('p', { class: 'hint', text: `Drag to orbit, right-drag to pan, wheel to zoom. Coordinates: ${frame}, z up, metres.` }));
  return sec;
}

// What the page knows of a picked cluster and its viewpoint.
function showPick(box, data, selection) {
  box.replaceChildren();
  if (!selection || selection.cluster < 0) {
    box.textContent = 'Click the part to inspect a cluster and its viewpoint.';
    return;
  }
  const c = selection.cluster;
  const rows = [['face', String(selection.face)], ['cluster', String(c)]];
  const p = data.plots;
  if (p && p.cluster_areas) {
    const area = decode(p.cluster_areas)[c];
    rows.push(['area', `${fmt(area * 1e6)} mm² (${fmt(area / p.sigma_e)} σe)`]);
  }
  const v = data.viewpoints;
  if (v) {
    rows.push(['viewpoint', kStatusNames[decode(v.status)[c]]]);
    rows.push(['ray angle', `${fmt((decode(v.ray_angle_rad)[c] * 180) / Math.PI)}°`]);
    if (v.jet_visibility_computed) rows.push(['jet visibility', `${fmt(100 * decode(v.jet_visibility)[c])} %`]);
    if (v.reasons[c]) rows.push(['reason', v.reasons[c]]);
  }
  box.append(table(['', ''], rows, 'pick'));
}

function animationControls(viewer, state) {
  const robot = viewer.robot;
  const slider = h('input', { type: 'range', id: 'time', min: '0', max: String(robot.duration), step: 'any', value: '0' });
  const label = h('output', { id: 'time-label' });
  const speed = h('select', { id: 'speed' }, ...[1, 5, 20, 100].map((s) => h('option', { value: String(s), text: `${s}×` })));
  speed.value = '20';
  const play = h('button', { type: 'button', id: 'play', text: 'Play' });
  const show = () => {
    const dwell = robot.dwellAt(robot.time);
    label.textContent = `t = ${robot.time.toFixed(2)} s of ${robot.duration.toFixed(1)} s` + (dwell ? ` · at viewpoint ${dwell.cluster}` : '');
    slider.value = String(robot.time);
  };
  const setTime = (t) => { viewer.setTime(t); show(); };
  let last = null;
  const step = (now) => {
    if (!state.playing) return;
    if (last !== null) {
      const t = robot.time + ((now - last) / 1000) * Number(speed.value);
      setTime(t >= robot.duration ? 0 : t);
    }
    last = now;
    requestAnimationFrame(step);
  };
  state.play = () => { if (state.playing) return; state.playing = true; play.textContent = 'Pause'; last = null; requestAnimationFrame(step); };
  state.pause = () => { state.playing = false; play.textContent = 'Play'; };
  play.addEventListener('click', () => (state.playing ? state.pause() : state.play()));
  slider.addEventListener('input', () => { state.pause(); setTime(Number(slider.value)); });
  state.setTime = setTime;
  show();
  // Several setups: one trajectory each, with the part turned as the operator turns it.
  const setups = viewer.setups();
  let chooser = null, instruction = null;
  if (setups.length > 0) {
    chooser = h('select', { id: 'setup' }, ...setups.map((s, k) => h('option', { value: String(k), text: `Setup ${k + 1} of ${setups.length} (${s.execution_s.toFixed(1)} s)` })));
    instruction = h('p', { id: 'setup-instruction', class: 'note', text: setups[0].instruction });
    state.setSetup = (k) => {
      state.pause();
      viewer.setSetup(k);
      chooser.value = String(k);
      instruction.textContent = setups[k].instruction;
      slider.max = String(robot.duration);
      setTime(0);
    };
    chooser.addEventListener('change', () => state.setSetup(Number(chooser.value)));
  }
  return h('fieldset', { id: 'animation' }, h('legend', { text: 'Robot trajectory' }), chooser, instruction,
    h('div', { class: 'row' }, play, speed), slider, label);
}

// Table I's figures: one decimal, two below 1 % (as the paper prints them).
function percent(v) {
  if (v === undefined || v === null) return '–';
  return v.toFixed(Math.abs(v) < 1 ? 2 : 1);
}

function table1Section(t1) {
  const rows = t1.rows;
  const meshes = [...new Set(rows.map((r) => r.mesh))];
  const get = (mesh, method) => rows.find((r) => r.mesh === mesh && r.method === method) || {};
  const criteria = [['Coverage (%)', 'coverage_pct'], ['Overlap (%)', 'overlap_pct'], ['RSD (%)', 'rsd_pct'], ['F_unreach (%)', 'f_unreach_pct']];
  // The paper's layout: one block of method columns per criterion.
  const head = h('thead', {},
    h('tr', {}, h('th', { rowspan: '2', text: 'mesh' }), ...criteria.map(([c]) => h('th', { colspan: String(kMethods.length), class: 'block', text: c }))),
    h('tr', {}, ...criteria.flatMap(() => kMethods.map((m) => h('th', { class: m === 'l1n' ? 'ours' : '', text: m })))));
  const body = h('tbody', {}, ...meshes.map((mesh) => h('tr', {}, h('th', { text: mesh }),
    ...criteria.flatMap(([, key]) => kMethods.map((m) => h('td', { class: m === 'l1n' ? 'ours' : '', text: percent(get(mesh, m)[key]) }))))));
  const charts = h('div', { class: 'charts' });
  const sec = section('table1', 'Table I', h('div', { class: 'wide' }, h('table', { class: 'table1' }, head, body)),
    h('p', { class: 'hint', text: 'l1n is the paper\u2019s method (highlighted); bl and bl3 are the random-viewpoint baseline with as many and three times as many viewpoints. Per-method figures and timings: table1.json.' }),
    charts);
  barChart(charts, {
    title: 'Cluster-area SD per method (cf. Fig. 3), mm²', yLabel: 'SD (mm²)',
    groups: meshes.map((mesh) => ({ label: mesh.replace(/\.[^.]+$/, ''), values: kCcvtMethods.map((m) => (get(mesh, m).area_sd_m2 ?? NaN) * 1e6) })),
    seriesNames: kCcvtMethods,
  });
  // Energies of different meshes and metrics differ in scale: each curve is
  // drawn relative to its first value.
  const relative = (values) => values.map((v) => v / values[0]);
  lineChart(charts, {
    title: 'l1n energy per iteration, E / E₁ (cf. Fig. 4)', xLabel: 'iteration', yLabel: 'E / E₁',
    series: meshes.filter((mesh) => get(mesh, 'l1n').energy_history).map((mesh) => ({ name: mesh.replace(/\.[^.]+$/, ''), values: relative(get(mesh, 'l1n').energy_history) })),
  });
  for (const mesh of meshes) {
    lineChart(charts, {
      title: `${mesh}: every energy, E / E₁`, xLabel: 'iteration', yLabel: 'E / E₁',
      series: kCcvtMethods.filter((m) => get(mesh, m).energy_history).map((m) => ({ name: m, values: relative(get(mesh, m).energy_history) })),
    });
  }
  return sec;
}

function main() {
  const state = { playing: false };
  window.coverpath = { ready: false, state };
  let data;
  try {
    data = readData();
  } catch (e) {
    document.getElementById('content').append(h('p', { class: 'warning', text: `This report could not read its data (${e.message}). report.json beside it holds the figures.` }));
    return;
  }
  window.coverpath.data = data;
  const content = document.getElementById('content');
  const report = data.report || {};
  document.title = data.title;
  document.getElementById('title').textContent = data.title;
  document.getElementById('subtitle').textContent = data.subtitle || '';
  if (data.mesh) {
    try {
      viewerSection(data, state);
    } catch (e) {
      // No WebGL (or a broken driver): the tables and plots still show.
      const scene = document.getElementById('scene');
      if (scene) scene.remove();
      state.viewer = null;
      content.append(section('scene', '3D view', h('p', { class: 'warning', text: `The 3D view could not start (${e.message}); this browser may lack WebGL. The figures below and report.json are complete.` })));
    }
  }
  if (data.table1) content.append(table1Section(data.table1));
  if (data.report) {
    content.append(metricsSection(report));
    const plots = segmentationPlots(data);
    if (plots) content.append(plots);
    content.append(timingsSection(report));
    const notes = notesSection(report);
    if (notes) content.append(notes);
  }
  const viewer = state.viewer;
  Object.assign(window.coverpath, {
    layers: () => (viewer ? [...viewer.layers.keys()] : []),
    setLayer: (name, on) => {
      viewer.setLayer(name, on);
      document.querySelector(`input[data-layer="${name}"]`).checked = on;
    },
    layerOn: (name) => viewer.layerOn(name),
    objectVisible: (name) => { const l = viewer.layers.get(name); return l && l.object ? l.object.visible : null; },
    setTime: (t) => state.setTime(t),
    time: () => viewer.robot.time,
    play: () => state.play(),
    pause: () => state.pause(),
    tcpAt: (t) => viewer.robot.tcpAt(t),
    dwells: () => (viewer && viewer.robot ? viewer.robot.dwells : []),
    setups: () => (viewer ? viewer.setups().length : 0),
    setSetup: (k) => state.setSetup(k),
    setup: () => (viewer && viewer.robot ? viewer.robot.setup : 0),
    partPose: () => (viewer ? Array.from(viewer.partGroup.matrix.elements) : []),
    holder: () => (viewer && viewer.holder ? Array.from(viewer.holder.matrix.elements).slice(12, 15) : null),
    pixelStats: () => viewer.pixelStats(),
    tipInWorld: (cluster) => viewer.tipInWorld(cluster),
    select: (face) => { viewer.select(face); showPick(document.getElementById('pick'), data, viewer.selection); },
    statuses: kStatusNames,
    ready: true,
  });
}

main();
