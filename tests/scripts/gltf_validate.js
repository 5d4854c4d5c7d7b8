// Runs the Khronos glTF validator on a .glb or .gltf and prints its report as
// JSON on stdout (the test asserts on it). Usage: node gltf_validate.js FILE
// The validator is looked up in .tools/node/node_modules (NODE_PATH may add
// other places); a missing validator is an error, not a skip.
const fs = require('fs');
const path = require('path');

const file = process.argv[2];
if (!file) {
  console.error('usage: node gltf_validate.js FILE');
  process.exit(2);
}
let validator;
try {
  validator = require(path.join(__dirname, '..', '..', '.tools', 'node', 'node_modules', 'gltf-validator'));
} catch (e) {
  validator = require('gltf-validator');
}
validator
  .validateBytes(new Uint8Array(fs.readFileSync(file)), { maxIssues: 100 })
  .then((report) => {
    console.log(JSON.stringify(report));
  })
  .catch((e) => {
    console.error('validation failed: ' + e);
    process.exit(1);
  });
