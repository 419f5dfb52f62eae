// node validate.mjs FILE.glb: runs the Khronos glTF-Validator on FILE, prints its report (JSON)
// and exits 1 when the report has errors (2 when the file cannot be read), else 0.
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

const file = process.argv[2];
if (!file) {
  console.error('usage: node validate.mjs FILE.glb');
  process.exit(2);
}
let data;
try {
  data = new Uint8Array(await readFile(file));
} catch (error) {
  console.error(`validate.mjs: cannot read ${file}: ${error.message}`);
  process.exit(2);
}
const report = await validator.validateBytes(data, {
  uri: path.basename(file),
  maxIssues: 0, // all of them
  externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri}: a .glb holds everything`)),
});
console.log(JSON.stringify(report, null, 2));
const { numErrors, numWarnings, numInfos, numHints } = report.issues;
console.error(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ${numHints} hints`);
process.exit(numErrors > 0 ? 1 : 0);
