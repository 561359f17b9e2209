// Writes www/demo/demo.json, the page's built-in demo recording: one real sp-sw-har execution (a
// phone in the trouser pocket and a smartwatch, accelerometer with gravity m/s^2 and gyroscope
// rad/s at about 100 Hz, UNIX ms; Matey-Sanz et al., Data in Brief 2023, CC BY 4.0), with the
// seated calibration tests/node/replay-sp-sw-har.mjs uses (the last second of the opening SEATED
// segment). Usage: node www/tools/make-demo.mjs [data/sp-sw-har/DATA] [s01_01]
import { writeFileSync, mkdirSync, existsSync } from "node:fs";
import { fileURLToPath } from "node:url";
import path from "node:path";
import { readSpSwHar, spSwHarFile, spSwHarPhoneMounting } from "../../scripts/sp-sw-har.mjs";

const root = fileURLToPath(new URL("../..", import.meta.url));
const data = process.argv[2] ?? path.join(root, "data/sp-sw-har/DATA");
const execution = process.argv[3] ?? "s01_01";
const out = path.join(root, "www/demo/demo.json");
const file = (device) => spSwHarFile(data, execution, device);
if (!existsSync(file("sp"))) {
  console.log(`no ${file("sp")}: demo recording not made (run scripts/unpack-data for it)`);
  process.exit(0);
}

function read(device) {
  const rows = readSpSwHar(file(device));
  return {
    t: rows.map((row) => row.t),
    acc: rows.flatMap((row) => row.acc.map((v) => +v.toFixed(4))),
    gyro: rows.flatMap((row) => row.gyro.map((v) => +v.toFixed(5))),
    label: rows.map((row) => row.label),
  };
}

const phone = read("sp");
const watch = read("sw");
const start = Math.max(phone.t[0], watch.t[0]);
// The first sample of either device after the opening SEATED segment.
const firstMoving = Math.min(...[phone, watch].map((d) => d.t[d.label.findIndex((l, i) => l !== "SEATED" && d.t[i] >= start)]));
const seated = (firstMoving - start) / 1000;
const labels = [];
for (let i = 0; i < phone.t.length; i++) if (i === 0 || phone.label[i] !== phone.label[i - 1]) labels.push([phone.t[i], phone.label[i]]);
const demo = {
  name: `sp-sw-har ${execution}`,
  credit: "sp-sw-har: Matey-Sanz et al., Data in Brief 2023, CC BY 4.0",
  note: "phone taken to be in the right pocket and the watch on the left wrist (the data does not say which)",
  calibration: { pose: "seated", atMs: firstMoving, seconds: +Math.min(1.0, seated - 0.05).toFixed(3) },
  // How the phone sat in the pocket (executions_info.csv), which gives its heading at calibration.
  mounting: { RP: spSwHarPhoneMounting(data, execution) },
  labels,
  devices: [
    { slot: "RP", kind: "phone", t: phone.t, acc: phone.acc, gyro: phone.gyro },
    { slot: "LW", kind: "watch", t: watch.t, acc: watch.acc, gyro: watch.gyro },
  ],
};
mkdirSync(path.dirname(out), { recursive: true });
writeFileSync(out, JSON.stringify(demo));
console.log(`${out}: ${execution}, ${((phone.t.at(-1) - start) / 1000).toFixed(1)} s, seated calibration over ${demo.calibration.seconds} s`);
