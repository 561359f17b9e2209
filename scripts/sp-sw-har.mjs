// Reads one device's CSV of an sp-sw-har execution (unpacked by scripts/unpack-data): per row the
// accelerometer with gravity (m/s^2), the gyroscope (rad/s), the UNIX ms timestamp and the label.
// Shared by the Node replay test, the browser test and the demo recording.
import fs from "node:fs";
import path from "node:path";

const HEADER = "x_acc,y_acc,z_acc,x_gyro,y_gyro,z_gyro,timestamp,label";

/** The CSV of `execution` (e.g. "s01_01") for `device`: "sp" (phone) or "sw" (watch). */
export function spSwHarFile(dataDir, execution, device) {
  return path.join(dataDir, execution.slice(0, 3), `${execution}_${device}.csv`);
}

/** Rows `{ t, acc: [x, y, z], gyro: [x, y, z], label }`; throws on a file of another layout. */
export function readSpSwHar(file) {
  const [header, ...lines] = fs.readFileSync(file, "utf8").trim().split("\n");
  if (header !== HEADER) throw new Error(`${file}: unexpected header ${header}`);
  return lines.map((line) => {
    const f = line.split(",");
    return { t: Number(f[6]), acc: f.slice(0, 3).map(Number), gyro: f.slice(3, 6).map(Number), label: f[7] };
  });
}
