// Khronos glTF-Validator over files: node validate.js [--json] a.glb [b.glb ...]
// Prints one summary line per file (or one JSON report per line with --json) and exits
// 1 when any file has an error, 2 when the validator itself fails.
const fs = require('fs');
const validator = require('gltf-validator');

(async () => {
  const args = process.argv.slice(2);
  const asJson = args[0] === '--json';
  const files = asJson ? args.slice(1) : args;
  let bad = 0;
  for (const f of files) {
    const r = await validator.validateBytes(new Uint8Array(fs.readFileSync(f)), { uri: f, maxIssues: 200 });
    const i = r.issues;
    if (asJson) {
      console.log(JSON.stringify({ file: f, errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos,
        hints: i.numHints, messages: i.messages, info: r.info }));
    } else {
      console.log(`${f}: validator ${r.validatorVersion} errors=${i.numErrors} warnings=${i.numWarnings} infos=${i.numInfos} hints=${i.numHints}`);
      for (const m of i.messages) console.log(`  [${['ERROR', 'WARNING', 'INFO', 'HINT'][m.severity]}] ${m.code} ${m.pointer || ''} ${m.message}`);
    }
    if (i.numErrors > 0) bad = 1;
  }
  process.exit(bad);
})().catch(e => { console.error('validator failed:', e); process.exit(2); });
