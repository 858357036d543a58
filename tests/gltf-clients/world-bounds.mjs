// Loads a GLB/glTF with three.js's GLTFLoader (in Node, no DOM; EXT_meshopt_compression through
// three's MeshoptDecoder) and prints the world-space bounding box of the first mesh that has
// morph targets (else the first mesh), with the node transforms of the scene applied: what an
// engine shows. Comparing it between an input and what morph-gltf wrote from it shows that the
// export sits where the input did.
//   node world-bounds.mjs ASSET...
// One line per asset: "world-bounds: NAME: min x y z max x y z" (6 significant digits).
// Exits 0, or 2 on usage or loading errors.
import { readFileSync } from 'node:fs';
import { basename, dirname, join } from 'node:path';
import { Box3 } from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node world-bounds.mjs ASSET...');
  process.exit(2);
}
globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) { super(type); Object.assign(this, init); }
};
const loader = new GLTFLoader().setMeshoptDecoder(MeshoptDecoder);

// Bounds need the geometry only: materials, textures and images are taken out before loading
// (facecap's KTX2 textures would need a transcoder).
function geometryOnly(doc) {
  for (const key of ['materials', 'textures', 'images', 'samplers']) delete doc[key];
  for (const m of doc.meshes ?? []) for (const p of m.primitives ?? []) delete p.material;
  for (const key of ['extensionsUsed', 'extensionsRequired'])
    if (doc[key]) doc[key] = doc[key].filter((e) => e !== 'KHR_texture_basisu' && e !== 'KHR_texture_transform');
  return doc;
}

// A .gltf's external buffers become data URIs (Node's fetch reads no files).
function inlined(doc, folder) {
  for (const b of doc.buffers ?? [])
    if (b.uri && !b.uri.startsWith('data:'))
      b.uri = 'data:application/octet-stream;base64,' +
              readFileSync(join(folder, decodeURIComponent(b.uri))).toString('base64');
  return doc;
}

function stripped(bytes, isText, folder) {
  if (isText) return JSON.stringify(inlined(geometryOnly(JSON.parse(new TextDecoder().decode(bytes))), folder));
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const jsonLength = view.getUint32(12, true);
  const doc = geometryOnly(JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength))));
  let json = new TextEncoder().encode(JSON.stringify(doc));
  const padded = new Uint8Array((json.length + 3) & ~3).fill(0x20);
  padded.set(json);
  const rest = bytes.subarray(20 + jsonLength);
  const out = new Uint8Array(20 + padded.length + rest.length);
  const w = new DataView(out.buffer);
  w.setUint32(0, 0x46546c67, true);
  w.setUint32(4, 2, true);
  w.setUint32(8, out.length, true);
  w.setUint32(12, padded.length, true);
  w.setUint32(16, 0x4e4f534a, true);
  out.set(padded, 20);
  out.set(rest, 20 + padded.length);
  return out.buffer;
}
const fmt = (v) => [v.x, v.y, v.z].map((c) => Number(c.toPrecision(6)).toString()).join(' ');
for (const file of files) {
  let gltf;
  try {
    const data = stripped(readFileSync(file), file.endsWith('.gltf'), dirname(file));
    gltf = await new Promise((resolve, reject) => loader.parse(data, '', resolve, reject));
  } catch (e) {
    console.error(`world-bounds: ${file}: ${e}`);
    process.exit(2);
  }
  const meshes = [];
  gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
  const mesh = meshes.find((m) => m.geometry.morphAttributes.position) ?? meshes[0];
  if (!mesh) {
    console.error(`world-bounds: ${file}: no mesh`);
    process.exit(2);
  }
  gltf.scene.updateMatrixWorld(true);
  const box = new Box3().setFromObject(mesh);
  console.log(`world-bounds: ${basename(file)}: min ${fmt(box.min)} max ${fmt(box.max)}`);
}
