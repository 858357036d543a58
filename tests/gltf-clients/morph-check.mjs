// Loads a GLB/glTF written by morph-gltf with three.js's GLTFLoader (in Node, no DOM), computes
// the morphed positions from the loaded morphAttributes for one weight vector, and compares
// them with a mesh that morph-apply wrote (OBJ `v` lines, same vertex order).
//   node morph-check.mjs ASSET EXPECTED.obj [--weight NAME=W]... [--tolerance T]
// Prints the target names three.js saw and the largest per-vertex (Euclidean) distance; exits 0
// when it is at most T plus 2 float32 ulps of the largest coordinate (in each component), 1
// otherwise, 2 on usage errors.
import { readFileSync } from 'node:fs';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

const args = process.argv.slice(2);
if (args.length < 2) {
  console.error('usage: node morph-check.mjs ASSET EXPECTED.obj [--weight NAME=W]... [--tolerance T]');
  process.exit(2);
}
const [assetPath, expectedPath] = args;
const weights = new Map();
let tolerance = 0;
for (let i = 2; i < args.length; i += 2) {
  if (args[i] === '--weight') {
    const eq = args[i + 1].lastIndexOf('=');
    weights.set(args[i + 1].slice(0, eq), Number(args[i + 1].slice(eq + 1)));
  } else if (args[i] === '--tolerance') {
    tolerance = Number(args[i + 1]);
  } else {
    console.error(`morph-check: unknown argument '${args[i]}'`);
    process.exit(2);
  }
}

// three.js's FileLoader (used for the base64 data URI of a .gltf) reports progress with the
// DOM's ProgressEvent, which Node 20 lacks.
globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) { super(type); Object.assign(this, init); }
};

const bytes = readFileSync(assetPath);
const data = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const gltf = await new Promise((resolve, reject) =>
  new GLTFLoader().parse(assetPath.endsWith('.gltf') ? new TextDecoder().decode(bytes) : data, '', resolve, reject));

let mesh = null;
gltf.scene.traverse((o) => { if (o.isMesh && !mesh) mesh = o; });
if (!mesh) {
  console.error('morph-check: no mesh in the asset');
  process.exit(1);
}
const geometry = mesh.geometry;
const names = Object.keys(mesh.morphTargetDictionary ?? {});
const morphs = geometry.morphAttributes.position ?? [];
console.log(`three: vertices=${geometry.attributes.position.count} targets=${morphs.length} relative=${geometry.morphTargetsRelative} names=${names.join(',')}`);
for (const name of weights.keys()) {
  if (!(name in (mesh.morphTargetDictionary ?? {}))) {
    console.error(`morph-check: three.js has no target '${name}'`);
    process.exit(1);
  }
}

// morphed = base + sum_i w_i * delta_i (relative morph targets), in double.
const base = geometry.attributes.position;
const morphed = new Float64Array(base.count * 3);
for (let v = 0; v < base.count; ++v) {
  morphed[3 * v] = base.getX(v);
  morphed[3 * v + 1] = base.getY(v);
  morphed[3 * v + 2] = base.getZ(v);
}
for (const [name, w] of weights) {
  const attr = morphs[mesh.morphTargetDictionary[name]];
  for (let v = 0; v < base.count; ++v) {
    morphed[3 * v] += w * attr.getX(v);
    morphed[3 * v + 1] += w * attr.getY(v);
    morphed[3 * v + 2] += w * attr.getZ(v);
  }
}

const expected = [];
for (const line of readFileSync(expectedPath, 'utf8').split('\n')) {
  const f = line.trim().split(/\s+/);
  if (f[0] === 'v') expected.push(Number(f[1]), Number(f[2]), Number(f[3]));
}
if (expected.length !== morphed.length) {
  console.error(`morph-check: '${expectedPath}' has ${expected.length / 3} vertices, the asset ${base.count}`);
  process.exit(1);
}
let maxDiff = 0, maxAbs = 0;
for (let i = 0; i < morphed.length; ++i) maxAbs = Math.max(maxAbs, Math.abs(expected[i]));
for (let v = 0; v < base.count; ++v) {
  let d2 = 0;
  for (let k = 0; k < 3; ++k) d2 += (morphed[3 * v + k] - expected[3 * v + k]) ** 2;
  maxDiff = Math.max(maxDiff, Math.sqrt(d2));
}
const ulp = maxAbs > 0 ? 2 ** (Math.floor(Math.log2(maxAbs)) - 23) : 0;
const slack = 2 * ulp * Math.sqrt(3);
const ok = maxDiff <= tolerance + slack;
console.log(`compare: ${ok ? 'ok' : 'FAILED'} max-distance ${maxDiff <= slack ? '<= 2 ulp' : maxDiff} (limit ${tolerance} + 2 ulp)`);
process.exit(ok ? 0 : 1);
