// The 3D view: the 22 SMPL joints as spheres and the bones between them as cylinders (two
// instanced meshes, two draw calls), a floor grid, orbit controls, and a camera that follows the
// pelvis across the floor.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

/** SMPL-22 parents, in the model's joint order (jointNames()). */
export const PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19];
const JOINTS = PARENTS.length;
const BONES = PARENTS.filter((p) => p >= 0).length;
/** Joints on the left side (SMPL: odd joints 1, 4, 7, 10, 13, 16, 18, 20) are tinted. */
const LEFT = new Set([1, 4, 7, 10, 13, 16, 18, 20]);
const RIGHT = new Set([2, 5, 8, 11, 14, 17, 19, 21]);

export class SkeletonView {
  /** Throws when WebGL is unavailable; the caller shows the fallback text. */
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, powerPreference: "low-power" });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    container.appendChild(this.renderer.domElement);

    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x0e151c);
    this.scene.fog = new THREE.Fog(0x0e151c, 5, 12);
    this.scene.add(new THREE.HemisphereLight(0xdfeaf5, 0x28323c, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(2, 4, 3);
    this.scene.add(sun);
    // 0.5 m squares; the grid moves with the body in whole squares, so the floor never ends.
    this.grid = floorGrid(24, 0.5);
    this.scene.add(this.grid);

    // The body faces +Z after calibration: look at it from the front, a little to its left.
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.05, 100);
    this.camera.position.set(1.3, 1.4, 3.0);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 0.9, 0);
    this.controls.enableDamping = true;
    this.controls.update();
    this.followed = new THREE.Vector3(0, 0, 0);

    const material = (color) => new THREE.MeshStandardMaterial({ color, roughness: 0.6, metalness: 0.05 });
    this.jointMesh = new THREE.InstancedMesh(new THREE.SphereGeometry(0.035, 12, 8), material(0xffffff), JOINTS);
    this.boneMesh = new THREE.InstancedMesh(new THREE.CylinderGeometry(0.022, 0.022, 1, 8, 1), material(0xffffff), BONES);
    const colour = (j) => new THREE.Color(LEFT.has(j) ? 0x4fc3f7 : RIGHT.has(j) ? 0xffb74d : 0xe0e0e0);
    for (let j = 0; j < JOINTS; j++) this.jointMesh.setColorAt(j, colour(j));
    let b = 0;
    for (let j = 0; j < JOINTS; j++) if (PARENTS[j] >= 0) this.boneMesh.setColorAt(b++, colour(j));
    this.jointMesh.frustumCulled = this.boneMesh.frustumCulled = false;
    this.scene.add(this.jointMesh, this.boneMesh);
    this.setPose(restPose());

    this.resize();
    new ResizeObserver(() => this.resize()).observe(container);
  }

  resize() {
    const { clientWidth: w, clientHeight: h } = this.container;
    if (!w || !h) return;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.resized = true;
  }

  /** One frame: `joints` holds 22 x 3 metres (Y up), from `offset` (a multiple of 66). */
  setPose(joints, offset = 0) {
    const m = new THREE.Matrix4();
    const p = new THREE.Vector3();
    const q = new THREE.Vector3();
    const mid = new THREE.Vector3();
    const dir = new THREE.Vector3();
    const rot = new THREE.Quaternion();
    const up = new THREE.Vector3(0, 1, 0);
    const scale = new THREE.Vector3();
    const at = (j, v) => v.set(joints[offset + j * 3], joints[offset + j * 3 + 1], joints[offset + j * 3 + 2]);
    let b = 0;
    for (let j = 0; j < JOINTS; j++) {
      at(j, p);
      m.makeTranslation(p.x, p.y, p.z);
      this.jointMesh.setMatrixAt(j, m);
      const parent = PARENTS[j];
      if (parent < 0) continue;
      at(parent, q);
      dir.subVectors(p, q);
      const length = dir.length();
      mid.addVectors(p, q).multiplyScalar(0.5);
      rot.setFromUnitVectors(up, length > 1e-6 ? dir.divideScalar(length) : up);
      scale.set(1, Math.max(length, 1e-4), 1);
      m.compose(mid, rot, scale);
      this.boneMesh.setMatrixAt(b++, m);
    }
    this.jointMesh.instanceMatrix.needsUpdate = true;
    this.boneMesh.instanceMatrix.needsUpdate = true;
    // Follow the pelvis over the floor, keeping the orbit the user chose.
    const root = at(0, p);
    const target = new THREE.Vector3(root.x, 0, root.z);
    const delta = target.sub(this.followed).multiplyScalar(0.15);
    this.followed.add(delta);
    this.controls.target.add(delta);
    this.camera.position.add(delta);
    this.grid.position.set(Math.round(this.followed.x * 2) / 2, 0, Math.round(this.followed.z * 2) / 2);
  }

  /** Draws when the pose changed (`force`) or the orbit moved; returns whether it drew. */
  render(force = false) {
    const moved = this.controls.update();
    if (!force && !moved && !this.resized) return false;
    this.resized = false;
    this.renderer.render(this.scene, this.camera);
    return true;
  }
}

/**
 * The floor: lines every `step` metres over `size`, each cut into `step`-long pieces (software
 * renderers such as SwiftShader drop a whole line that passes behind the camera).
 */
function floorGrid(size, step) {
  const half = size / 2;
  const n = Math.round(size / step);
  const points = [];
  const colours = [];
  const major = new THREE.Color(0x6f8fab), minor = new THREE.Color(0x3a4f63);
  for (let i = 0; i <= n; i++) {
    const c = -half + i * step;
    const colour = Math.abs(c) < 1e-9 ? major : minor;
    for (let k = 0; k < n; k++) {
      const a = -half + k * step, b = a + step;
      points.push(c, 0, a, c, 0, b, a, 0, c, b, 0, c);
      for (let v = 0; v < 4; v++) colours.push(colour.r, colour.g, colour.b);
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.Float32BufferAttribute(points, 3));
  geometry.setAttribute("color", new THREE.Float32BufferAttribute(colours, 3));
  return new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ vertexColors: true }));
}

/** A standing figure for before the first frame (metres, Y up, facing +Z). */
export function restPose() {
  const joints = [
    [0, 0.95, 0], [0.09, 0.88, 0], [-0.09, 0.88, 0], [0, 1.07, 0], [0.1, 0.5, 0.01], [-0.1, 0.5, 0.01],
    [0, 1.2, 0], [0.1, 0.09, -0.03], [-0.1, 0.09, -0.03], [0, 1.26, 0.01], [0.11, 0.03, 0.09], [-0.11, 0.03, 0.09],
    [0, 1.48, 0], [0.08, 1.39, 0], [-0.08, 1.39, 0], [0, 1.6, 0.03], [0.18, 1.42, 0], [-0.18, 1.42, 0],
    [0.21, 1.16, -0.02], [-0.21, 1.16, -0.02], [0.22, 0.92, 0.02], [-0.22, 0.92, 0.02],
  ];
  return Float32Array.from(joints.flat());
}
