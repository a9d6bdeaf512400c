// A skeleton drawn in 3D from GetPoses (the engine's forward kinematics): bones as cylinders,
// joints as spheres coloured by group, a ground grid, an orbit camera that can follow the root.
import * as THREE from '/three/build/three.module.js';
import { OrbitControls } from '/three/examples/jsm/controls/OrbitControls.js';

export const COLORS = {
  major: 0xe8833a,     // the paper's major group (cluster 0)
  minor: 0x5b8fd6,     // every other cluster
  endSite: 0x8a94a6,
  bone: 0xc9d1de,
  highlight: 0xfff04d,
};

export class SkeletonView {
  // container: an element the canvas fills. poses: api.poses() result.
  constructor(container, poses, { groups = null, interactive = true } = {}) {
    this.poses = poses;
    this.meta = poses.meta;
    this.frame = 0;
    this.follow = false;
    this.offset = null;  // optional [x, y, z] added to every point (plain cut alignment)
    const w = container.clientWidth || 400, h = container.clientHeight || 300;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setSize(w, h);
    this.renderer.setClearColor(0x161a21);
    container.appendChild(this.renderer.domElement);
    this.canvas = this.renderer.domElement;
    this.scene = new THREE.Scene();
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x334455, 1.0));
    const sun = new THREE.DirectionalLight(0xffffff, 0.6);
    sun.position.set(1, 2, 1.5);
    this.scene.add(sun);

    const b = this.bounds();
    this.size = Math.max(b.height, 1e-6);
    const P = this.meta.points;
    const r = this.size * 0.018;
    this.jointMeshes = [];
    const sphere = new THREE.SphereBufferGeometry(1, 12, 8);
    for (let i = 0; i < P; i++) {
      const end = i >= this.meta.joint_count;
      const color = end ? COLORS.endSite : groups ? (groups[i] === 0 ? COLORS.major : COLORS.minor) : COLORS.minor;
      const m = new THREE.Mesh(sphere, new THREE.MeshLambertMaterial({ color }));
      m.scale.setScalar(end ? r * 0.6 : (groups && groups[i] === 0 ? r * 1.35 : r));
      m.userData = { baseColor: color, baseScale: m.scale.x };
      this.scene.add(m);
      this.jointMeshes.push(m);
    }
    const cyl = new THREE.CylinderBufferGeometry(1, 1, 1, 8);
    cyl.translate(0, 0.5, 0);
    this.bones = [];
    const boneMat = new THREE.MeshLambertMaterial({ color: COLORS.bone });
    for (let i = 0; i < P; i++) {
      const p = this.meta.parents[i];
      if (p < 0) continue;
      const m = new THREE.Mesh(cyl, boneMat);
      m.userData = { child: i, parent: p };
      this.scene.add(m);
      this.bones.push(m);
    }
    const grid = new THREE.GridHelper(this.size * 12, 24, 0x4a5466, 0x2b323d);
    grid.position.set(b.center[0], b.minY, b.center[2]);
    this.scene.add(grid);
    this.grid = grid;

    this.camera = new THREE.PerspectiveCamera(40, w / h, this.size * 0.01, this.size * 200);
    this.target = new THREE.Vector3(b.center[0], b.minY + this.size * 0.5, b.center[2]);
    this.camera.position.set(this.target.x + this.size * 1.6, this.target.y + this.size * 0.6,
      this.target.z + this.size * 2.4);
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.target.copy(this.target);
    this.controls.enabled = interactive;
    this.controls.update();
    this.controls.addEventListener('change', () => this.render());
    this._tmp = { a: new THREE.Vector3(), b: new THREE.Vector3(), up: new THREE.Vector3(0, 1, 0) };
    this.lastRoot = null;
    this.setFrame(0);
  }

  // Height and centre of the first frame's points (sets the camera, grid and bone sizes).
  bounds() {
    const { positions } = this.poses, P = this.meta.points;
    let minY = Infinity, maxY = -Infinity, cx = 0, cz = 0;
    for (let i = 0; i < P; i++) {
      const y = positions[i * 3 + 1];
      minY = Math.min(minY, y); maxY = Math.max(maxY, y);
      cx += positions[i * 3]; cz += positions[i * 3 + 2];
    }
    return { minY, height: maxY - minY, center: [cx / P, 0, cz / P] };
  }

  point(frame, i, out) {
    const o = (frame * this.meta.points + i) * 3, p = this.poses.positions;
    out.set(p[o], p[o + 1], p[o + 2]);
    if (this.offset) { out.x += this.offset[0]; out.y += this.offset[1]; out.z += this.offset[2]; }
    return out;
  }

  frames() { return this.meta.frame_count; }

  setFrame(f) {
    this.frame = Math.max(0, Math.min(this.frames() - 1, f | 0));
    const { a, b, up } = this._tmp;
    for (let i = 0; i < this.jointMeshes.length; i++) this.point(this.frame, i, this.jointMeshes[i].position);
    for (const m of this.bones) {
      this.point(this.frame, m.userData.parent, a);
      this.point(this.frame, m.userData.child, b);
      b.sub(a);
      const len = b.length();
      m.position.copy(a);
      m.scale.set(this.size * 0.008, Math.max(len, 1e-9), this.size * 0.008);
      if (len > 0) m.quaternion.setFromUnitVectors(up, b.divideScalar(len));
    }
    const root = this.meta.root_joint >= 0 ? this.meta.root_joint : 0;
    const rp = this.point(this.frame, root, new THREE.Vector3());
    if (this.follow && this.lastRoot) {
      const d = rp.clone().sub(this.lastRoot);
      d.y = 0;
      this.camera.position.add(d);
      this.controls.target.add(d);
      this.grid.position.x += 0;  // the grid stays on the ground; the camera moves over it
    }
    this.lastRoot = rp;
    if (this.follow) this.controls.update();
    this.render();
  }

  // Lights joint i up (or none with -1): a bright, larger sphere.
  highlight(i) {
    this.jointMeshes.forEach((m, k) => {
      const on = k === i;
      m.material.color.setHex(on ? COLORS.highlight : m.userData.baseColor);
      m.scale.setScalar(on ? m.userData.baseScale * 1.9 : m.userData.baseScale);
    });
    this.highlighted = i;
    this.render();
  }

  // The joint under a mouse position on the canvas, or -1.
  pick(clientX, clientY) {
    const rect = this.canvas.getBoundingClientRect();
    const v = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1,
      -((clientY - rect.top) / rect.height) * 2 + 1);
    const ray = new THREE.Raycaster();
    ray.setFromCamera(v, this.camera);
    const hits = ray.intersectObjects(this.jointMeshes.slice(0, this.meta.joint_count));
    return hits.length ? this.jointMeshes.indexOf(hits[0].object) : -1;
  }

  render() { this.renderer.render(this.scene, this.camera); }

  resize(w, h) {
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  dispose() {
    this.controls.dispose();
    this.renderer.dispose();
    this.renderer.forceContextLoss();
    this.canvas.remove();
  }
}

// Drives views from one clock: play, pause, speed, loop; time in seconds of the first view's
// clip. Each view shows the frame at that time on its own frame rate (synchronised playback).
export class Player {
  constructor(views, { onTick = () => {} } = {}) {
    this.views = views;
    this.time = 0;
    this.speed = 1;
    this.loop = true;
    this.playing = false;
    this.onTick = onTick;
    this.stats = { ticks: 0, framesShown: 0, skipped: 0 };
    this._raf = null;
    this._last = null;
  }

  duration() {
    return Math.max(...this.views.map((v) => (v.frames() - 1) * v.meta.frame_time * v.meta.stride));
  }

  frameOf(view, t) {
    const dt = view.meta.frame_time * view.meta.stride;
    const n = view.frames();
    let f = Math.floor(t / dt + 1e-6);
    return this.loop ? f % n : Math.min(f, n - 1);
  }

  seek(t) {
    this.time = Math.max(0, t);
    for (const v of this.views) v.setFrame(this.frameOf(v, this.time));
    this.onTick(this);
  }

  play() {
    if (this.playing) return;
    this.playing = true;
    this._last = null;
    const step = (now) => {
      if (!this.playing) return;
      if (this._last !== null) {
        let t = this.time + ((now - this._last) / 1000) * this.speed;
        const d = this.duration();
        if (t > d + 1e-9) {
          if (this.loop) t = d > 0 ? t % (d + this.views[0].meta.frame_time) : 0;
          else { t = d; this.playing = false; }
        }
        this.time = t;
      }
      this._last = now;
      const v0 = this.views[0];
      const before = v0.frame;
      for (const v of this.views) v.setFrame(this.frameOf(v, this.time));
      const moved = v0.frame - before;
      this.stats.ticks++;
      if (moved !== 0) this.stats.framesShown++;
      if (moved > 1) this.stats.skipped += moved - 1;  // clip frames never drawn
      this.onTick(this);
      this._raf = requestAnimationFrame(step);
    };
    this._raf = requestAnimationFrame(step);
  }

  pause() {
    this.playing = false;
    if (this._raf) cancelAnimationFrame(this._raf);
    this.onTick(this);
  }

  stop() { this.pause(); }
}
