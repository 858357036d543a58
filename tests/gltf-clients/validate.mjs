// Runs the Khronos glTF-Validator on each file named on the command line and prints one stable
// summary line per file, then every error and warning:
//   validate: face.glb: errors=0 warnings=0
//     error ACCESSOR_MIN_MISMATCH /accessors/2/min/0: <message>
// Exits 0 when no file has an error, 1 when one has, 2 on a usage or loading problem.
import { readFileSync } from 'node:fs';
import { basename } from 'node:path';
import validator from 'gltf-validator';

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node validate.mjs FILE.glb|FILE.gltf...');
  process.exit(2);
}
const kSeverity = ['error', 'warning', 'info', 'hint'];
let failed = false;
for (const file of files) {
  let report;
  try {
    report = await validator.validateBytes(new Uint8Array(readFileSync(file)), {
      uri: basename(file),
      maxIssues: 0,
      externalResourceFunction: () => Promise.reject(new Error('external resources are not loaded')),
    });
  } catch (e) {
    console.error(`validate: ${file}: ${e}`);
    process.exit(2);
  }
  const n = report.issues;
  console.log(`validate: ${basename(file)}: errors=${n.numErrors} warnings=${n.numWarnings}`);
  for (const m of n.messages) {
    if (m.severity > 1) continue;
    console.log(`  ${kSeverity[m.severity]} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  }
  if (n.numErrors > 0) failed = true;
}
process.exit(failed ? 1 : 0);
