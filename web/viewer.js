// The report page's 3D viewer: the reconstructed mesh (µm, decimated for display) that
// WriteReport embeds as base64 in <script id="semfield-mesh" type="application/json">,
// shaded and turned with the mouse (drag: turn, wheel: zoom, right drag: pan). esbuild
// bundles this file with three.js into one script that the report inlines, so the page
// needs no network. window.semfieldViewer exposes the state for the browser test.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

function decode(base64, Type) {
  const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
  return new Type(bytes.buffer);
}

function start() {
  const container = document.getElementById('viewer');
  const data = JSON.parse(document.getElementById('semfield-mesh').textContent);
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(decode(data.positions, Float32Array), 3));
  geometry.setIndex(new THREE.BufferAttribute(decode(data.indices, Uint32Array), 1));
  geometry.computeVertexNormals();
  geometry.computeBoundingBox();
  geometry.computeBoundingSphere();
  const box = geometry.boundingBox;
  const centre = box.getCenter(new THREE.Vector3());
  const radius = geometry.boundingSphere.radius;

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f4f2);
  const material = new THREE.MeshStandardMaterial({
    color: 0xd9d0c1, roughness: 0.65, metalness: 0.0, side: THREE.DoubleSide,
  });
  const mesh = new THREE.Mesh(geometry, material);
  scene.add(mesh);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x6b6358, 1.1));

  // z is up (the stage normal); the camera starts oblique, as a tilted SEM view.
  const camera = new THREE.PerspectiveCamera(30, 1, radius / 100, radius * 100);
  camera.up.set(0, 0, 1);
  const key = new THREE.DirectionalLight(0xffffff, 1.6);
  key.position.set(-0.5, 0.6, 1.0);
  camera.add(key);  // a headlight that turns with the view, aimed along it
  camera.add(key.target);
  key.target.position.set(0, 0, -1);
  scene.add(camera);

  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio);
  container.appendChild(renderer.domElement);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(centre);

  const home = (elevation_deg, azimuth_deg) => {
    const e = THREE.MathUtils.degToRad(elevation_deg), a = THREE.MathUtils.degToRad(azimuth_deg);
    const distance = radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2)) * 0.85;
    camera.position.set(centre.x + distance * Math.cos(e) * Math.cos(a),
      centre.y + distance * Math.cos(e) * Math.sin(a), centre.z + distance * Math.sin(e));
    controls.target.copy(centre);
    controls.update();
  };
  const render = () => renderer.render(scene, camera);
  const resize = () => {
    const width = container.clientWidth, height = Math.max(320, Math.round(width * 0.6));
    renderer.setSize(width, height);
    camera.aspect = width / height;
    camera.updateProjectionMatrix();
    render();
  };
  controls.addEventListener('change', render);
  window.addEventListener('resize', resize);
  for (const [id, action] of [
    ['view-oblique', () => home(35, -60)],
    ['view-top', () => home(89.9, -90)],
    ['view-wireframe', () => { material.wireframe = !material.wireframe; render(); }],
  ]) {
    const button = document.getElementById(id);
    if (button) button.addEventListener('click', action);
  }
  home(35, -60);
  resize();
  window.semfieldViewer = { ready: true, triangles: geometry.index.count / 3, renderer, camera };
}

start();
