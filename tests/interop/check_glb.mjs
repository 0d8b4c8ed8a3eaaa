// node check_glb.mjs FILE.glb VERTICES FRAMES
// 1. The Khronos glTF validator (npm gltf-validator) must report no errors.
// 2. three.js's GLTFLoader (npm three) must load it under Node with VERTICES vertices, a morph
//    target per frame after the first, and one clip whose weight track has FRAMES keyframes.
// Exit code 0 = pass; 1 = a check failed (the reason is printed).
import { readFile } from "node:fs/promises";
import process from "node:process";

let validator, GLTFLoader;
try {
  validator = await import("gltf-validator");
  ({ GLTFLoader } = await import("three/examples/jsm/loaders/GLTFLoader.js"));
} catch (e) {
  console.error(
    "check_glb: cannot load gltf-validator/three (" + e.message + ").\n" +
      "Run `npm ci` in tests/interop first (CI does).");
  process.exit(1);
}

const [file, vertsArg, framesArg] = process.argv.slice(2);
const expectedVerts = Number(vertsArg);
const expectedFrames = Number(framesArg);
const bytes = new Uint8Array(await readFile(file));
let failed = false;
const fail = (msg) => {
  console.error("FAIL: " + msg);
  failed = true;
};

const report = await validator.validateBytes(bytes, { uri: file, maxIssues: 100 });
const { numErrors, numWarnings } = report.issues;
console.log(`gltf-validator: ${numErrors} errors, ${numWarnings} warnings`);
for (const m of report.issues.messages) {
  if (m.severity <= 1) console.log(`  ${m.severity === 0 ? "error" : "warning"} ${m.code}: ${m.message} ${m.pointer ?? ""}`);
}
if (numErrors !== 0) fail(`gltf-validator reported ${numErrors} errors`);

const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const gltf = await new Promise((resolve, reject) =>
  new GLTFLoader().parse(buffer, "", resolve, reject));
const meshes = [];
gltf.scene.traverse((o) => {
  if (o.isMesh) meshes.push(o);
});
if (meshes.length !== 1) fail(`expected 1 mesh, three.js found ${meshes.length}`);
const geometry = meshes[0]?.geometry;
const verts = geometry?.attributes.position.count;
const targets = geometry?.morphAttributes.position?.length ?? 0;
console.log(`three.js: ${verts} vertices, ${targets} morph targets, ${gltf.animations.length} clips`);
if (verts !== expectedVerts) fail(`expected ${expectedVerts} vertices, three.js loaded ${verts}`);
if (targets !== expectedFrames - 1) fail(`expected ${expectedFrames - 1} morph targets, got ${targets}`);
if (expectedFrames > 1) {
  if (gltf.animations.length !== 1) fail(`expected 1 animation clip, got ${gltf.animations.length}`);
  const track = gltf.animations[0]?.tracks[0];
  const keys = track?.times.length;
  console.log(`three.js: clip '${gltf.animations[0]?.name}' ${gltf.animations[0]?.duration} s, ${keys} keyframes`);
  if (keys !== expectedFrames) fail(`expected ${expectedFrames} keyframes, got ${keys}`);
  // Keyframe 2 of the weights track must select morph target 1 only.
  if (expectedFrames > 2) {
    const w = Array.from(track.values.slice(2 * targets, 3 * targets));
    if (w[1] !== 1 || w.reduce((a, b) => a + b, 0) !== 1) fail(`keyframe 2 weights are ${w}`);
  }
}
process.exit(failed ? 1 : 0);
