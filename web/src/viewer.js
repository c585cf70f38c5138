// The 3D view of a plan: the part with its clusters, generators, the coverage
// path, the viewpoint rays by status, the cell and the robot animated along
// its trajectory. Frames as in the artifacts: the robot base frame is the
// world (REP-103, z up, metres); the part's own objects sit in a group posed
// by the part's placement.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';
import { LineSegments2 } from 'three/addons/lines/LineSegments2.js';
import { LineSegmentsGeometry } from 'three/addons/lines/LineSegmentsGeometry.js';
import { decode } from './data.js';

export const kStatusNames = ['clear', 'corrected', 'occluded', 'unrecoverable'];
export const kStatusColours = ['#2ca02c', '#ff7f0e', '#d62728', '#9467bd'];
const kNeutral = [0.78, 0.78, 0.8];
const kUncovered = [1.0, 0.0, 0.66];
const kUnplanned = [0.55, 0.0, 1.0];   // no planned viewpoint blows it
const kUncleaned = [1.0, 0.33, 0.0];   // the robot program does not clean it
const kUnblowable = [0.1, 0.1, 0.1];   // no nozzle pose can blow it

function srgbToLinear(c) {
  const colour = new THREE.Color();
  colour.setRGB(c[0], c[1], c[2], THREE.SRGBColorSpace);
  return [colour.r, colour.g, colour.b];
}

function matrixFromColumnMajor(values) {
  const m = new THREE.Matrix4();
  m.fromArray(values);
  return m;
}

// Frames 0..n of the arm at q, in the base frame (n joints; frame n is the
// flange): frame k = frame k-1 · origin · R(axis, q_k) · post, as the page's
// robot.joints give them (robot/kinematics.h joint_frames).
export function jointFrames(joints, q) {
  const frames = [new THREE.Matrix4()];
  joints.forEach((joint, i) => {
    const axis = new THREE.Vector3(joint.axis[0], joint.axis[1], joint.axis[2]);
    const turn = new THREE.Matrix4().makeRotationAxis(axis, q[i]);
    frames.push(frames[i].clone().multiply(matrixFromColumnMajor(joint.origin)).multiply(turn)
      .multiply(matrixFromColumnMajor(joint.post)));
  });
  return frames;
}

// Joint positions at time t by linear interpolation between trajectory points
// (they are at most a tenth of a second apart and include every corner).
export function jointsAt(trajectory, t, n) {
  const { times, positions } = trajectory;
  const count = times.length;
  if (count === 0) return new Array(n).fill(0);
  if (t <= times[0]) return Array.from(positions.subarray(0, n));
  if (t >= times[count - 1]) return Array.from(positions.subarray(n * (count - 1), n * count));
  let lo = 0, hi = count - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid; else hi = mid;
  }
  const s = (t - times[lo]) / (times[hi] - times[lo]);
  const q = [];
  for (let j = 0; j < n; ++j) q.push(positions[n * lo + j] + s * (positions[n * hi + j] - positions[n * lo + j]));
  return q;
}

function partGeometry(data) {
  const vertices = decode(data.mesh.vertices);
  const faces = decode(data.mesh.faces);
  const nf = faces.length / 3;
  const positions = new Float32Array(nf * 9);
  for (let f = 0; f < nf; ++f) {
    for (let k = 0; k < 3; ++k) {
      const v = faces[3 * f + k];
      positions.set(vertices.subarray(3 * v, 3 * v + 3), 9 * f + 3 * k);
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(nf * 9), 3));
  geometry.computeVertexNormals();
  geometry.computeBoundingSphere();
  return { geometry, numFaces: nf };
}

function pointsObject(coords, colour, size) {
  if (coords.length === 0) return new THREE.Group();
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(coords, 3));
  return new THREE.Points(g, new THREE.PointsMaterial({ color: colour, size, sizeAttenuation: false }));
}

// Segments (pairs of points) drawn `width` CSS pixels wide; an empty group
// when there are none.
function segmentsObject(coords, colour, width) {
  if (coords.length === 0) return new THREE.Group();
  const g = new LineSegmentsGeometry();
  g.setPositions(coords);
  return new LineSegments2(g, new LineMaterial({ color: colour, linewidth: width }));
}

// The polyline's parts as segment pairs (no segment joins two parts).
function pathObject(path) {
  const points = decode(path.points);
  const n = points.length / 3;
  const starts = [...path.part_starts, n];
  const pairs = [];
  for (let p = 0; p + 1 < starts.length; ++p) {
    for (let i = starts[p]; i + 1 < starts[p + 1]; ++i) {
      pairs.push(...points.subarray(3 * i, 3 * i + 6));
    }
  }
  return segmentsObject(new Float32Array(pairs), '#1f4fd8', 2.5);
}

function capsuleMesh(capsule, material) {
  const a = new THREE.Vector3(...capsule.a), b = new THREE.Vector3(...capsule.b);
  const axis = b.clone().sub(a);
  const mesh = new THREE.Mesh(new THREE.CapsuleGeometry(capsule.radius, axis.length(), 6, 16), material);
  mesh.position.copy(a.clone().add(b).multiplyScalar(0.5));
  if (axis.length() > 0) mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), axis.normalize());
  mesh.name = capsule.name;
  return mesh;
}

function obstacleMesh(obstacle) {
  const material = new THREE.MeshLambertMaterial({ color: '#8a8f98', transparent: true, opacity: 0.35, depthWrite: false });
  let geometry;
  if (obstacle.shape === 'box') {
    geometry = new THREE.BoxGeometry(...obstacle.size);
  } else if (obstacle.shape === 'cylinder') {
    geometry = new THREE.CylinderGeometry(obstacle.radius, obstacle.radius, obstacle.length, 32);
    geometry.rotateX(Math.PI / 2);  // three's cylinders run along y, ours along z
  } else {
    geometry = new THREE.BoxGeometry(...obstacle.size);  // a mesh obstacle: its bounding box
    material.wireframe = true;
  }
  const mesh = new THREE.Mesh(geometry, material);
  mesh.matrixAutoUpdate = false;
  mesh.matrix.copy(matrixFromColumnMajor(obstacle.pose));
  mesh.name = obstacle.name;
  return mesh;
}

class Robot {
  constructor(spec) {
    this.spec = spec;
    this.trajectory = {
      times: decode(spec.trajectory.times),
      positions: decode(spec.trajectory.positions),
    };
    this.group = new THREE.Group();
    this.frames = [];
    const linkMaterial = new THREE.MeshStandardMaterial({ color: '#5b7db1', roughness: 0.6, metalness: 0.1 });
    const toolMaterial = new THREE.MeshStandardMaterial({ color: '#333842', roughness: 0.5 });
    const n = spec.joints.length;
    for (let k = 0; k <= n; ++k) {
      const frame = new THREE.Group();
      frame.matrixAutoUpdate = false;
      this.group.add(frame);
      this.frames.push(frame);
    }
    for (const capsule of spec.capsules) this.frames[capsule.frame].add(capsuleMesh(capsule, linkMaterial));
    const nozzle = new THREE.Mesh(new THREE.CylinderGeometry(spec.tool.radius, spec.tool.radius * 0.6, spec.tool.length, 24), toolMaterial);
    nozzle.rotation.x = Math.PI / 2;
    nozzle.position.z = spec.tool.length / 2;
    nozzle.name = 'nozzle';
    this.frames[n].add(nozzle);
    this.duration = spec.execution_s;
    this.dwells = spec.dwells;
    this.setup = 0;
    this.setTime(0);
  }

  // With several setups: the k-th one's trajectory (the part's pose is the viewer's).
  useSetup(k) {
    const setup = this.spec.setups[k];
    this.setup = k;
    this.trajectory = { times: decode(setup.trajectory.times), positions: decode(setup.trajectory.positions) };
    this.duration = setup.execution_s;
    this.dwells = setup.dwells;
    this.setTime(0);
  }

  setTime(t) {
    this.time = Math.min(Math.max(0, t), this.duration);
    const frames = jointFrames(this.spec.joints, jointsAt(this.trajectory, this.time, this.spec.joints.length));
    frames.forEach((m, k) => { this.frames[k].matrix.copy(m); this.frames[k].matrixWorldNeedsUpdate = true; });
  }

  tcpAt(t) {
    const frames = jointFrames(this.spec.joints, jointsAt(this.trajectory, t, this.spec.joints.length));
    const tcp = new THREE.Vector3(0, 0, this.spec.tool.length).applyMatrix4(frames[frames.length - 1]);
    return [tcp.x, tcp.y, tcp.z];
  }

  // The dwell at time t, if any.
  dwellAt(t) {
    return this.dwells.find((d) => t >= d.start_s && t <= d.start_s + d.duration_s) || null;
  }
}

export class Viewer {
  constructor(container, data) {
    this.container = container;
    this.data = data;
    this.layers = new Map();  // name -> {label, object | apply(on), on}
    this.selectedCluster = -1;
    this.selection = null;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color('#f4f5f7');
    this.camera = new THREE.PerspectiveCamera(35, 1, 1e-4, 100);
    this.camera.up.set(0, 0, 1);
    this.scene.add(this.camera);
    const sky = new THREE.HemisphereLight('#ffffff', '#666670', 1.6);
    sky.position.set(0, 0, 1);  // z up
    this.scene.add(sky);
    // A key light that moves with the camera, shining along its view.
    const key = new THREE.DirectionalLight('#ffffff', 1.8);
    key.position.set(0.3, 0.5, 1);
    key.target.position.set(0, 0, -1);
    this.camera.add(key);
    this.camera.add(key.target);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());

    this.partGroup = new THREE.Group();
    this.partGroup.matrixAutoUpdate = false;
    if (data.part_pose) this.partGroup.matrix.copy(matrixFromColumnMajor(data.part_pose));
    this.scene.add(this.partGroup);
    this.buildPart();
    this.buildOverlays();
    this.buildCell();
    this.fit('part');
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  buildPart() {
    const { geometry, numFaces } = partGeometry(this.data);
    this.numFaces = numFaces;
    this.faceCluster = this.data.clusters ? decode(this.data.clusters.face_cluster) : null;
    this.faceFlags = this.data.face_flags ? decode(this.data.face_flags) : null;
    const rgb = this.data.clusters ? decode(this.data.clusters.colours) : null;
    this.clusterColours = [];
    if (rgb) for (let c = 0; c < rgb.length / 3; ++c) this.clusterColours.push(srgbToLinear([rgb[3 * c] / 255, rgb[3 * c + 1] / 255, rgb[3 * c + 2] / 255]));
    this.neutral = srgbToLinear(kNeutral);
    this.uncovered = srgbToLinear(kUncovered);
    this.unplanned = srgbToLinear(kUnplanned);
    this.uncleaned = srgbToLinear(kUncleaned);
    this.unblowable = srgbToLinear(kUnblowable);
    this.mesh = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({
      vertexColors: true, side: THREE.DoubleSide,
      // Pushed back a little so the path and rays drawn on the surface win the depth test.
      polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
    }));
    this.mesh.name = 'part';
    this.partGroup.add(this.mesh);
    this.addLayer('part', 'Part', this.mesh, true);
    if (this.faceCluster) this.addColourLayer('clusters', 'Cluster colours', true);
    if (this.faceFlags) {
      this.addColourLayer('unreached', 'Unreached faces darker (normal > θ₀ from the generator\u2019s)', true);
      if (this.data.coverage_known) this.addColourLayer('uncovered', 'Uncovered faces (beyond r_c of every generator)', false);
      if (this.data.planned_known) this.addColourLayer('unplanned', 'Not blown by any planned viewpoint (r_c, θ₀, clear jet)', false);
      if (this.data.delivered_known) this.addColourLayer('uncleaned', 'Not cleaned by the program (executed viewpoints, rays used)', false);
      if (this.data.unblowable_known) this.addColourLayer('unblowable', 'Unblowable faces (every jet within θ₀ blocked at the standoff)', false);
    }
    this.paintFaces();
  }

  // Face colours from the colour layers: cluster or neutral, darker when
  // unreached; orange when the program leaves it, violet when no planned
  // viewpoint blows it, magenta when uncovered (the first layer on wins).
  paintFaces() {
    const colour = this.mesh.geometry.getAttribute('color');
    const clusters = this.layerOn('clusters'), unreached = this.layerOn('unreached'), uncovered = this.layerOn('uncovered');
    const unplanned = this.layerOn('unplanned'), uncleaned = this.layerOn('uncleaned'), unblowable = this.layerOn('unblowable');
    for (let f = 0; f < this.numFaces; ++f) {
      let c = clusters && this.faceCluster && this.faceCluster[f] >= 0 ? this.clusterColours[this.faceCluster[f]] : this.neutral;
      const flags = this.faceFlags ? this.faceFlags[f] : 0;
      if (unblowable && (flags & 16)) c = this.unblowable;
      else if (uncleaned && (flags & 8)) c = this.uncleaned;
      else if (unplanned && (flags & 4)) c = this.unplanned;
      else if (uncovered && (flags & 2)) c = this.uncovered;
      else if (unreached && (flags & 1)) c = [c[0] * 0.25, c[1] * 0.25, c[2] * 0.25];
      if (this.selectedCluster >= 0 && this.faceCluster && this.faceCluster[f] === this.selectedCluster) {
        c = [0.5 + 0.5 * c[0], 0.5 + 0.5 * c[1], 0.5 + 0.5 * c[2]];
      }
      for (let k = 0; k < 3; ++k) colour.setXYZ(3 * f + k, c[0], c[1], c[2]);
    }
    colour.needsUpdate = true;
  }

  buildOverlays() {
    const d = this.data;
    if (d.clusters && d.clusters.generators) {
      const generators = pointsObject(decode(d.clusters.generators), '#ffd400', 7);
      generators.name = 'generators';
      this.partGroup.add(generators);
      this.addLayer('generators', 'Generators', generators, true);
    }
    if (d.path) {
      const path = pathObject(d.path);
      path.name = 'path';
      this.partGroup.add(path);
      this.addLayer('path', 'Coverage path', path, true);
    }
    if (d.viewpoints) {
      const tips = decode(d.viewpoints.tips), targets = decode(d.viewpoints.targets), status = decode(d.viewpoints.status);
      kStatusNames.forEach((name, s) => {
        if (name === 'unrecoverable' && !d.viewpoints.robot) return;  // a verdict of the robot stage
        const pairs = [], points = [];
        for (let i = 0; i < status.length; ++i) {
          if (status[i] !== s) continue;
          pairs.push(...tips.subarray(3 * i, 3 * i + 3), ...targets.subarray(3 * i, 3 * i + 3));
          points.push(...tips.subarray(3 * i, 3 * i + 3));
        }
        const group = new THREE.Group();
        group.name = `rays-${name}`;
        group.add(segmentsObject(new Float32Array(pairs), kStatusColours[s], 1.5));
        group.add(pointsObject(new Float32Array(points), kStatusColours[s], 4));
        this.partGroup.add(group);
        const count = points.length / 3;
        this.addLayer(`rays-${name}`, `Rays: ${name} (${count})`, group, true, kStatusColours[s]);
      });
    }
  }

  // Where the nozzle tip goes over the whole trajectory.
  tcpPathGeometry() {
    const { times } = this.robot.trajectory;
    const tcp = new Float32Array(3 * times.length);
    for (let i = 0; i < times.length; ++i) tcp.set(this.robot.tcpAt(times[i]), 3 * i);
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(tcp, 3));
    return g;
  }

  // Several setups: the part drawn in the k-th pose, with that setup's trajectory.
  setups() { return (this.robot && this.robot.spec.setups) || []; }
  setSetup(k) {
    const setup = this.setups()[k];
    if (!setup) return;
    this.partGroup.matrix.copy(matrixFromColumnMajor(setup.part_pose));
    this.partGroup.matrixWorldNeedsUpdate = true;
    this.showHolder(setup);
    this.robot.useSetup(k);
    this.tcpPath.geometry.dispose();
    this.tcpPath.geometry = this.tcpPathGeometry();
    this.render();
  }

  // The holder of a setup (each stands under its own part).
  showHolder(setup) {
    if (this.holder) {
      this.cellGroup.remove(this.holder);
      this.holder.geometry.dispose();
      this.holder = null;
    }
    if (setup && setup.holder) {
      this.holder = obstacleMesh(setup.holder);
      this.holder.name = 'holder';
      this.cellGroup.add(this.holder);
    }
  }

  buildCell() {
    const d = this.data;
    if (!d.robot) return;
    const cell = new THREE.Group();
    cell.name = 'cell';
    this.cellGroup = cell;
    for (const o of d.robot.obstacles) cell.add(obstacleMesh(o));
    if (d.robot.setups) this.showHolder(d.robot.setups[0]);
    cell.add(new THREE.AxesHelper(0.1));
    this.scene.add(cell);
    this.addLayer('cell', 'Cell (table, holder, obstacles)', cell, true);
    this.robot = new Robot(d.robot);
    this.robot.group.name = 'robot';
    this.scene.add(this.robot.group);
    this.addLayer('robot', 'Robot and nozzle', this.robot.group, true);
    const tcpPath = new THREE.Line(this.tcpPathGeometry(), new THREE.LineBasicMaterial({ color: '#0b7a75' }));
    tcpPath.name = 'tcp-path';
    this.tcpPath = tcpPath;
    this.scene.add(tcpPath);
    this.addLayer('tcp-path', 'Nozzle tip path (trajectory)', tcpPath, false, '#0b7a75');
  }

  // Calls onPick({face, cluster}) when the part is clicked (not dragged).
  enablePicking(onPick) {
    const canvas = this.renderer.domElement;
    const raycaster = new THREE.Raycaster();
    let down = null;
    canvas.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
    canvas.addEventListener('pointerup', (e) => {
      if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return;
      const rect = canvas.getBoundingClientRect();
      const ndc = new THREE.Vector2(((e.clientX - rect.left) / rect.width) * 2 - 1, -((e.clientY - rect.top) / rect.height) * 2 + 1);
      raycaster.setFromCamera(ndc, this.camera);
      const hit = this.mesh.visible ? raycaster.intersectObject(this.mesh, false)[0] : null;
      this.select(hit ? hit.faceIndex : -1);
      onPick(this.selection);
    });
  }

  // Selects the cluster of a face (-1: none) and lightens it.
  select(face) {
    const cluster = face >= 0 && this.faceCluster ? this.faceCluster[face] : -1;
    this.selection = face >= 0 ? { face, cluster } : null;
    this.selectedCluster = cluster;
    this.paintFaces();
    this.render();
  }

  addLayer(name, label, object, on, swatch = null) {
    this.layers.set(name, { name, label, object, on, swatch });
    if (object) object.visible = on;
  }

  addColourLayer(name, label, on) {
    this.layers.set(name, { name, label, object: null, on, swatch: null });
  }

  layerOn(name) {
    const layer = this.layers.get(name);
    return Boolean(layer && layer.on);
  }

  setLayer(name, on) {
    const layer = this.layers.get(name);
    if (!layer) throw new Error(`no layer ${name}`);
    layer.on = on;
    if (layer.object) layer.object.visible = on;
    else this.paintFaces();
    this.render();
  }

  // Frames the part (or the whole cell with the robot).
  fit(what) {
    const box = new THREE.Box3();
    this.scene.updateMatrixWorld(true);
    if (what === 'cell' && this.robot) {
      box.expandByObject(this.robot.group);
      box.expandByObject(this.partGroup);
    } else {
      box.expandByObject(this.mesh);
    }
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const r = Math.max(sphere.radius, 1e-3);
    const dir = new THREE.Vector3(1.0, -1.4, 0.9).normalize();
    this.camera.position.copy(sphere.center).addScaledVector(dir, (r / Math.sin((this.camera.fov * Math.PI) / 360)) * 0.8);
    this.camera.near = r / 100;
    this.camera.far = r * 100;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(sphere.center);
    this.controls.update();
    this.render();
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth), h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }

  // A viewpoint's nozzle tip in world coordinates (the part placed).
  tipInWorld(cluster) {
    const tips = decode(this.data.viewpoints.tips);
    const p = new THREE.Vector3(tips[3 * cluster], tips[3 * cluster + 1], tips[3 * cluster + 2]);
    return p.applyMatrix4(this.partGroup.matrix).toArray();
  }

  setTime(t) {
    if (!this.robot) return;
    this.robot.setTime(t);
    this.render();
  }

  // Mean and variance of the rendered image's luminance (0..255), sampled.
  pixelStats() {
    this.render();
    const gl = this.renderer.getContext();
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const pixels = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
    let n = 0, sum = 0, sum2 = 0;
    for (let i = 0; i < w * h; i += 7) {
      const y = 0.2126 * pixels[4 * i] + 0.7152 * pixels[4 * i + 1] + 0.0722 * pixels[4 * i + 2];
      sum += y; sum2 += y * y; ++n;
    }
    const mean = sum / n;
    return { width: w, height: h, mean, variance: sum2 / n - mean * mean };
  }
}
