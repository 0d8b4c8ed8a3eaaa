// The three.js drawing behind the renderer interface of controller.js: one shaded mesh per shown
// motion over a ground grid. It only copies the positions the server sent into GPU buffers.
import * as THREE from 'three';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';

import {motionColour, strainColour} from './colours.js';
import {frameSlice} from './protocol.js';

export class ThreeRenderer {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({canvas, antialias: true, preserveDrawingBuffer: true});
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x23272e);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
    this.camera.position.set(1.5, 1.2, 2.5);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0, 0.5, 0);
    this.controls.addEventListener('change', () => this.draw());
    this.scene.add(new THREE.HemisphereLight(0xdde6ff, 0x30302a, 1.4));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(2, 4, 3);
    this.scene.add(sun);
    this.grid = new THREE.GridHelper(10, 40, 0x7a828e, 0x464c56);
    this.scene.add(this.grid);
    this.meshes = {};
    this.frames = {};
    this.strain = {};
    this.index = null;
    this.vertexCount = 0;
    this.frame = 0;
    this.framed = false;
    this.shown = ['result'];
    this.layout = 'side';
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
  }

  resize() {
    const w = this.canvas.clientWidth || 640;
    const h = this.canvas.clientHeight || 400;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.draw();
  }

  setMesh(vertexCount, triangles) {
    this.vertexCount = vertexCount;
    this.index = new THREE.BufferAttribute(triangles, 1);
  }

  meshFor(which) {
    if (this.meshes[which]) return this.meshes[which];
    const geometry = new THREE.BufferGeometry();
    geometry.setIndex(this.index);
    const positions = new THREE.BufferAttribute(new Float32Array(3 * this.vertexCount), 3);
    positions.setUsage(THREE.DynamicDrawUsage);
    geometry.setAttribute('position', positions);
    const colours = new THREE.BufferAttribute(new Float32Array(3 * this.vertexCount).fill(1), 3);
    colours.setUsage(THREE.DynamicDrawUsage);
    geometry.setAttribute('color', colours);
    const material = new THREE.MeshStandardMaterial({
      color: motionColour(which), side: THREE.DoubleSide, roughness: 0.75, metalness: 0.0,
      transparent: false, opacity: 1,
    });
    const mesh = new THREE.Mesh(geometry, material);
    mesh.name = which;
    this.scene.add(mesh);
    this.meshes[which] = mesh;
    return mesh;
  }

  setFrames(which, frames) {
    this.frames[which] = frames;
    this.meshFor(which);
    if (!this.framed && which === 'result') {
      this.frameCamera(frames);
      this.framed = true;
    }
  }

  setStrain(which, strain) {
    this.strain[which] = strain;
    const mesh = this.meshFor(which);
    mesh.material.vertexColors = Boolean(strain);
    mesh.material.color.set(strain ? 0xffffff : motionColour(which));
    mesh.material.needsUpdate = true;
  }

  setLayout(shown, layout) {
    this.shown = shown;
    this.layout = layout;
    const width = this.extent ? this.extent.x * 1.25 : 1.5;
    shown.forEach((which, i) => {
      const mesh = this.meshFor(which);
      const offset = layout === 'side' ? (i - (shown.length - 1) / 2) * width : 0;
      mesh.position.set(offset, 0, 0);
      const ghost = layout === 'overlay' && which !== 'result' && shown.length > 1;
      mesh.material.transparent = ghost;
      mesh.material.opacity = ghost ? 0.45 : 1;
      mesh.material.depthWrite = !ghost;
      mesh.material.needsUpdate = true;
    });
    for (const [which, mesh] of Object.entries(this.meshes)) {
      mesh.visible = shown.includes(which) && Boolean(this.frames[which]);
    }
    this.draw();
  }

  frameCamera(frames) {
    const box = new THREE.Box3();
    const p = frameSlice(frames, 0);
    const v = new THREE.Vector3();
    for (let i = 0; i < p.length; i += 3) box.expandByPoint(v.set(p[i], p[i + 1], p[i + 2]));
    const size = box.getSize(new THREE.Vector3());
    const centre = box.getCenter(new THREE.Vector3());
    this.extent = size;
    const radius = Math.max(size.x, size.y, size.z, 0.1);
    this.controls.target.copy(centre);
    this.camera.position.set(centre.x + radius * 0.9, centre.y + radius * 0.8,
                             centre.z + radius * 2.2);
    this.camera.near = radius / 100;
    this.camera.far = radius * 100;
    this.camera.updateProjectionMatrix();
    this.grid.position.y = 0;
    this.grid.scale.setScalar(Math.max(0.2, radius / 2));
    this.controls.update();
  }

  showFrame(frame) {
    this.frame = frame;
    for (const which of this.shown) {
      const frames = this.frames[which];
      const mesh = this.meshes[which];
      if (!frames || !mesh) continue;
      const f = Math.min(frame, frames.frameCount - 1);
      const geometry = mesh.geometry;
      geometry.attributes.position.array.set(frameSlice(frames, f));
      geometry.attributes.position.needsUpdate = true;
      geometry.computeVertexNormals();
      geometry.computeBoundingSphere();
      const strain = this.strain[which];
      if (strain) {
        const colours = geometry.attributes.color.array;
        const values = strain.values.subarray(f * strain.vertexCount,
                                              (f + 1) * strain.vertexCount);
        for (let i = 0; i < values.length; i++) {
          const [r, g, b] = strainColour(values[i]);
          colours[3 * i] = r;
          colours[3 * i + 1] = g;
          colours[3 * i + 2] = b;
        }
        geometry.attributes.color.needsUpdate = true;
      }
    }
    this.draw();
  }

  draw() {
    this.renderer.render(this.scene, this.camera);
  }
}
