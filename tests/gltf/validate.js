// Validates glTF files with the Khronos glTF validator (npm package gltf-validator).
// Usage: node tests/gltf/validate.js FILE.glb [FILE.gltf ...]; exits 1 on any error or warning.
// CI (.ci/run) installs the package with `npm ci --prefix tests/gltf` and runs this on exports.
const validator = require('gltf-validator');
const fs = require('fs');

async function main() {
    let failed = false;
    for (const path of process.argv.slice(2)) {
        const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(path)));
        const issues = report.issues;
        console.log(`${path}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ${issues.numInfos} infos, ${issues.numHints} hints`);
        for (const m of issues.messages.filter((m) => m.severity <= 1)) {
            console.log(`  ${m.code}: ${m.message} (${m.pointer || ''})`);
        }
        if (issues.numErrors > 0 || issues.numWarnings > 0) failed = true;
    }
    process.exit(failed ? 1 : 0);
}
main().catch((e) => { console.error(e); process.exit(1); });
