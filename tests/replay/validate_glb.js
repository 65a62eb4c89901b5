// Validates .glb files with Khronos' glTF-Validator (npm gltf-validator, installed into
// web/node_modules by scripts/install-deps.sh). Prints one line per file with the counts, then
// every message; exit 1 when a file has an error or a warning.
//   node validate_glb.js WEB_DIR FILE.glb...
'use strict';
const fs = require('fs');
const path = require('path');
const [webDir, ...files] = process.argv.slice(2);
let validator;
try {
  validator = require(path.join(path.resolve(webDir), 'node_modules', 'gltf-validator'));
} catch (e) {
  console.log('error: no gltf-validator in ' + webDir + '/node_modules (scripts/install-deps.sh installs it): ' + e.message);
  process.exit(1);
}
(async () => {
  let bad = 0;
  for (const f of files) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(f)), {maxIssues: 100});
    const i = report.issues;
    console.log(`${f}: glTF-Validator ${report.validatorVersion}: ${i.numErrors} errors, ${i.numWarnings} warnings, ` +
                `${i.numInfos} infos, ${i.numHints} hints; ${report.info.totalVertexCount} vertices, ` +
                `${report.info.totalTriangleCount} triangles, ${report.info.animationCount} animations`);
    for (const m of i.messages) console.log(`  ${['error', 'warning', 'info', 'hint'][m.severity]} ${m.code} ${m.pointer || ''}: ${m.message}`);
    if (i.numErrors > 0 || i.numWarnings > 0) bad++;
  }
  process.exit(bad ? 1 : 0);
})().catch(e => { console.log('error: ' + e); process.exit(1); });
