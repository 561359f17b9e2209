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

/** How the phone sat in the pocket in `execution`, from executions_info.csv, as the session's
 *  mounting names it: "front" is the screen facing out, "back" towards the leg, "_inv" upside down. */
export function spSwHarPhoneMounting(dataDir, execution) {
  const names = { front: "top-up-screen-out", back: "top-up-screen-in", front_inv: "top-down-screen-out", back_inv: "top-down-screen-in" };
  const row = fs.readFileSync(path.join(dataDir, "executions_info.csv"), "utf8").split("\n").map((line) => line.split(",")).find((f) => f[0] === execution);
  const mounting = row && names[row[1]];
  if (!mounting) throw new Error(`executions_info.csv: no phone orientation for ${execution}`);
  return mounting;
}
