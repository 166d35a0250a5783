// Runs the Khronos glTF-Validator (npm gltf-validator) on .glb files and
// prints TAP: one test per file, failing on any error or warning (infos
// and hints are listed, not counted).
//   node validate.mjs FILE.glb...
import { readFile } from 'node:fs/promises';
import { basename } from 'node:path';
import validator from 'gltf-validator';

const files = process.argv.slice(2);
let failed = 0;
for (const [i, file] of files.entries()) {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: basename(file),
    maxIssues: 0,
    format: 'glb',
  });
  const { numErrors, numWarnings, numInfos, numHints } = report.issues;
  console.log(`# ${file}: validator ${report.validatorVersion}: ` +
    `${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ` +
    `${numHints} hints`);
  const info = report.info || {};
  console.log(`# ${info.totalVertexCount} vertices, ${info.totalTriangleCount} ` +
    `triangles, morph targets: ${info.hasMorphTargets}, textures: ${info.hasTextures}`);
  for (const m of report.issues.messages.slice(0, 40))
    console.log(`#   severity ${m.severity} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  const ok = numErrors === 0 && numWarnings === 0;
  if (!ok) failed++;
  console.log(`${ok ? '' : 'not '}ok ${i + 1} - ${basename(file)}: ` +
    `${numErrors} errors, ${numWarnings} warnings`);
}
console.log(`1..${files.length}`);
process.exit(failed ? 1 : 0);
