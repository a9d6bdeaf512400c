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
  // container: an element the canvas fills. poses: api.poses() result. groups: the cluster of
  // each joint (0 = major) to colour them, or null.
  constructor(container, poses, { groups = null, interactive = true } = {}) {
    this.poses = poses;
    this.meta = poses.meta;
    this.frame = 0;
    this.follow = true;
    this.highlighted = -1;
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
    const P = this.meta.points, J = this.meta.joint_count;
    const r = this.size * 0.018;
    // One mesh per point and per bone, sharing one geometry and one material per kind (three's
    // InstancedMesh of r111 mixes up the instance matrices of two instanced meshes).
    const kindOf = (i) => (i >= J ? 'end' : groups && groups[i] === 0 ? 'major' : 'minor');
    const radius = { major: r * 1.35, minor: r, end: r * 0.6 };
    const material = {
      major: new THREE.MeshLambertMaterial({ color: COLORS.major }),
      minor: new THREE.MeshLambertMaterial({ color: COLORS.minor }),
      end: new THREE.MeshLambertMaterial({ color: COLORS.endSite }),
    };
    const sphere = new THREE.SphereBufferGeometry(1, 10, 6);
    this.slots = [];  // point -> {mesh, radius}
    for (let i = 0; i < P; i++) {
      const kind = kindOf(i);
      const mesh = new THREE.Mesh(sphere, material[kind]);
      mesh.scale.setScalar(radius[kind]);
      this.slots.push({ mesh, radius: radius[kind] });
      this.scene.add(mesh);
    }
    // The link from a static parent (Bandai's joint_Root at the origin) to the moving root is
    // not a bone: it is not drawn.
    const cyl = new THREE.CylinderBufferGeometry(1, 1, 1, 8);
    cyl.translate(0, 0.5, 0);
    const boneMaterial = new THREE.MeshLambertMaterial({ color: COLORS.bone });
    this.bones = [];
    for (let i = 0; i < P; i++) {
      const p = this.meta.parents[i];
      if (p < 0 || i === this.meta.root_joint) continue;
      const mesh = new THREE.Mesh(cyl, boneMaterial);
      this.bones.push({ mesh, parent: p, child: i });
      this.scene.add(mesh);
    }
    this.lit = new THREE.Mesh(sphere, new THREE.MeshBasicMaterial({ color: COLORS.highlight }));
    this.lit.visible = false;
    this.scene.add(this.lit);

    const grid = new THREE.GridHelper(this.size * 16, 32, 0x4a5466, 0x2b323d);
    grid.position.set(b.root[0], b.minY, b.root[2]);
    this.scene.add(grid);
    this.grid = grid;

    this.camera = new THREE.PerspectiveCamera(40, w / h, this.size * 0.01, this.size * 400);
    const target = new THREE.Vector3(b.root[0], b.minY + this.size * 0.5, b.root[2]);
    this.camera.position.set(target.x + this.size * 1.2, target.y + this.size * 0.45, target.z + this.size * 1.9);
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.target.copy(target);
    this.controls.enabled = interactive;
    this.controls.update();
    this.controls.addEventListener('change', () => this.render());
    this._v = { a: new THREE.Vector3(), b: new THREE.Vector3(), up: new THREE.Vector3(0, 1, 0) };
    this.setFrame(0);
  }

  // Height of the first frame's points, its floor and the moving root's position.
  bounds() {
    const { positions } = this.poses, P = this.meta.points;
    let minY = Infinity, maxY = -Infinity;
    for (let i = 0; i < P; i++) {
      const y = positions[i * 3 + 1];
      minY = Math.min(minY, y); maxY = Math.max(maxY, y);
    }
    const j = Math.max(0, this.meta.root_joint);
    return { minY, height: maxY - minY, root: [positions[j * 3], 0, positions[j * 3 + 2]] };
  }

  point(frame, i, out) {
    const o = (frame * this.meta.points + i) * 3, p = this.poses.positions;
    return out.set(p[o], p[o + 1], p[o + 2]);
  }

  frames() { return this.meta.frame_count; }

  setFrame(f) {
    this.frame = Math.max(0, Math.min(this.frames() - 1, f | 0));
    const { a, b, up } = this._v;
    for (let i = 0; i < this.slots.length; i++) this.point(this.frame, i, this.slots[i].mesh.position);
    const t = this.size * 0.008;
    for (const bone of this.bones) {
      this.point(this.frame, bone.parent, a);
      this.point(this.frame, bone.child, b);
      b.sub(a);
      const len = b.length();
      bone.mesh.position.copy(a);
      bone.mesh.scale.set(t, Math.max(len, 1e-9), t);
      if (len > 0) bone.mesh.quaternion.setFromUnitVectors(up, b.divideScalar(len));
    }
    if (this.highlighted >= 0) this.placeHighlight();
    if (this.follow) {
      // The camera keeps its offset from the target; the target follows the root over the ground.
      this.point(this.frame, Math.max(0, this.meta.root_joint), a);
      const d = b.set(a.x - this.controls.target.x, 0, a.z - this.controls.target.z);
      this.controls.target.add(d);
      this.camera.position.add(d);
      this.camera.lookAt(this.controls.target);
    }
    this.render();
  }

  placeHighlight() {
    const slot = this.slots[this.highlighted];
    this.point(this.frame, this.highlighted, this.lit.position);
    this.lit.scale.setScalar(slot.radius * 1.9);
  }

  // Lights joint i up (or none with -1): a larger bright sphere over it.
  highlight(i) {
    this.highlighted = i >= 0 && i < this.meta.joint_count ? i : -1;
    this.lit.visible = this.highlighted >= 0;
    if (this.lit.visible) this.placeHighlight();
    this.render();
  }

  // The joint drawn nearest to a mouse position on the canvas (within 14 px), or -1.
  pick(clientX, clientY) {
    const rect = this.canvas.getBoundingClientRect();
    let best = -1, bestD = 14 * 14;
    const v = this._v.a;
    for (let i = 0; i < this.meta.joint_count; i++) {
      this.point(this.frame, i, v).project(this.camera);
      const x = rect.left + ((v.x + 1) / 2) * rect.width, y = rect.top + ((1 - v.y) / 2) * rect.height;
      const d = (x - clientX) ** 2 + (y - clientY) ** 2;
      if (d < bestD) { bestD = d; best = i; }
    }
    return best;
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
    this.stats = { ticks: 0, framesShown: 0, skipped: 0, workMs: 0 };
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
    this._last = performance.now();  // the clock runs from now, not from the first tick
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
      const work = performance.now();
      for (const v of this.views) v.setFrame(this.frameOf(v, this.time));
      this.stats.workMs += performance.now() - work;  // pose update and draw calls, per tick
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
