// Packs pkg/ with `npm pack`, installs the tarball into a new, empty Node project (offline: the
// package has no dependencies) and runs every ```js example of the README's "In JavaScript"
// section there unchanged, each as its own module (a ```javascript fragment, such as the one that
// needs a server, is shown, not run). Fails if packing, installing or any example
// fails, if an example prints nothing, or if the installed package lacks its licence of the
// weights. Usage: node tests/node/packed-install.mjs (after scripts/build-wasm).
import { execFileSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import assert from "node:assert";
import { fileURLToPath } from "node:url";

const root = path.join(path.dirname(fileURLToPath(import.meta.url)), "..", "..");
const run = (command, args, cwd) => execFileSync(command, args, { cwd, encoding: "utf8", stdio: ["ignore", "pipe", "inherit"] });

const readme = fs.readFileSync(path.join(root, "README.md"), "utf8");
const section = readme.split("\n## In JavaScript")[1]?.split("\n## ")[0];
assert.ok(section, "README.md has no '## In JavaScript' section");
const examples = [...section.matchAll(/```js\n([\s\S]*?)```/g)].map((match) => match[1]);
assert.ok(examples.length >= 2, `expected the README's two JS examples, found ${examples.length}`);

const work = fs.mkdtempSync(path.join(os.tmpdir(), "ego4o-pack-"));
const packed = JSON.parse(run("npm", ["pack", "--json", "--pack-destination", work], path.join(root, "pkg")))[0];
const tarball = path.join(work, packed.filename);
const app = path.join(work, "app");
fs.mkdirSync(app);
fs.writeFileSync(path.join(app, "package.json"), JSON.stringify({ name: "app", private: true, type: "module" }));
run("npm", ["install", "--offline", "--no-audit", "--no-fund", tarball], app);

const installed = path.join(app, "node_modules", "ego4o");
assert.ok(fs.existsSync(path.join(installed, "LICENSE-WEIGHTS.md")), "the package lacks LICENSE-WEIGHTS.md");
const manifest = JSON.parse(fs.readFileSync(path.join(installed, "package.json"), "utf8"));
assert.match(manifest.license, /CC-BY-NC-4\.0/, "package.json's licence must name the weights' CC BY-NC 4.0");

const outputs = examples.map((code, i) => {
  const file = path.join(app, `example-${i + 1}.mjs`);
  fs.writeFileSync(file, code);
  const output = run("node", [file], app).trim();
  assert.ok(output.length > 0, `README example ${i + 1} printed nothing`);
  return output;
});
console.log(JSON.stringify({
  tarball: packed.filename,
  tarball_bytes: fs.statSync(tarball).size,
  unpacked_bytes: packed.unpackedSize,
  files: packed.files.map((f) => f.path),
  examples: outputs,
}, null, 1));
fs.rmSync(work, { recursive: true, force: true });
