// Run the Khronos glTF validator (npm package gltf-validator) on GLB files; print one JSON report.
// Usage: node gltf_validate.mjs <path to node_modules/gltf-validator> FILE.glb ...
import fs from 'fs';
import path from 'path';
import {createRequire} from 'module';

const require = createRequire(import.meta.url);
const validator = require(process.argv[2]);
const reports = [];
for (const file of process.argv.slice(3)) {
  const data = new Uint8Array(fs.readFileSync(file));
  const r = await validator.validateBytes(data, {uri: path.basename(file), maxIssues: 1000});
  reports.push({file, errors: r.issues.numErrors, warnings: r.issues.numWarnings, messages: r.issues.messages});
}
console.log(JSON.stringify(reports));
