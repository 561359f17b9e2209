// Turns wasm-bindgen's web-target output in pkg/ into the npm package: a Node entry that loads
// the wasm from disk (the web entry fetches it beside itself), package.json with exports for
// both (name, version and description from the crate's Cargo.toml), the README, and the licence
// of the weights inside the wasm.
import fs from "node:fs";

const pkg = new URL("../pkg/", import.meta.url);
const cargo = fs.readFileSync(new URL("../Cargo.toml", import.meta.url), "utf8");
const field = (name) => {
  const found = cargo.match(new RegExp(`^${name} = "(.*)"$`, "m"));
  if (!found) throw new Error(`Cargo.toml has no ${name}`);
  return found[1];
};
const generated = { name: field("name"), version: field("version"), description: field("description") };
fs.copyFileSync(new URL("../README.md", import.meta.url), new URL("README.md", pkg));

fs.writeFileSync(new URL("node.js", pkg), `// Node entry: the same module as ego4o.js, compiled from the bytes on disk at import.
import { readFileSync } from "node:fs";
import { initSync } from "./ego4o.js";

const exports = initSync({ module: readFileSync(new URL("./ego4o_bg.wasm", import.meta.url)) });

export * from "./ego4o.js";

/** Already done at import in Node; kept so the same code runs in pages and in Node. */
export default async function init() {
  return exports;
}
`);

fs.writeFileSync(new URL("LICENSE-WEIGHTS.md", pkg), `# Licences

- The code (the JavaScript and the WebAssembly compiled from the ego4o crate): MIT OR Apache-2.0.
- The model weights embedded in \`ego4o_bg.wasm\` were trained on the Bandai-Namco-Research-Motiondataset
  1 and 2 (https://github.com/BandaiNamcoResearchInc/Bandai-Namco-Research-Motiondataset), licensed
  CC BY-NC 4.0 (https://creativecommons.org/licenses/by-nc/4.0/). The weights inherit that licence:
  attribution, non-commercial use only. They were also trained on HDM05's training actors (Mueller et al.,
  Documentation Mocap Database HDM05, CG-2007-2, 2007; http://resources.mpi-inf.mpg.de/HDM05/), released for
  research use with citation: cite that report. A commercial product needs weights trained on data that
  allows it (pass them to \`new MotionCapture(encoderBytes, priorBytes)\`).
- The offline text table embedded for \`TextEmbedder\` holds all-MiniLM-L6-v2's vocabulary (Apache-2.0,
  https://huggingface.co/sentence-transformers/all-MiniLM-L6-v2) and word-piece vectors fitted to MiniLM's
  features of descriptions made from the same data's labels and motion: the terms above apply to it too.
`);

const files = ["ego4o_bg.wasm", "ego4o.js", "ego4o.d.ts", "ego4o_bg.wasm.d.ts", "node.js", "README.md", "LICENSE-WEIGHTS.md"];
for (const name of files) {
  if (!fs.existsSync(new URL(name, pkg))) throw new Error(`pkg/${name} is missing: did scripts/build-wasm run wasm-bindgen?`);
}
const manifest = {
  name: generated.name,
  version: generated.version,
  description: generated.description,
  license: "(MIT OR Apache-2.0) AND CC-BY-NC-4.0",
  type: "module",
  files,
  main: "./node.js",
  browser: "./ego4o.js",
  types: "./ego4o.d.ts",
  exports: {
    ".": { types: "./ego4o.d.ts", node: "./node.js", default: "./ego4o.js" },
    "./ego4o_bg.wasm": "./ego4o_bg.wasm",
    "./package.json": "./package.json",
  },
  sideEffects: ["./node.js"],
  engines: { node: ">=18" },
  keywords: ["motion-capture", "imu", "pose-estimation", "webassembly", "smpl"],
};
fs.writeFileSync(new URL("package.json", pkg), JSON.stringify(manifest, null, 2) + "\n");
console.log(`pkg/: ${manifest.name}@${manifest.version}, ${files.length} files`);
