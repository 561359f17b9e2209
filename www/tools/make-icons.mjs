// Writes the app icons (PNG) from the same stick figure as icons/icon.svg: an RGBA raster drawn
// with 4x4 supersampling, encoded with node:zlib. Usage: node www/tools/make-icons.mjs
import { deflateSync } from "node:zlib";
import { writeFileSync } from "node:fs";
import { fileURLToPath } from "node:url";

const out = fileURLToPath(new URL("../icons/", import.meta.url));
const hex = (h) => [parseInt(h.slice(1, 3), 16), parseInt(h.slice(3, 5), 16), parseInt(h.slice(5, 7), 16)];
const BG = hex("#16202b"), LIMB = hex("#4fc3f7"), HEAD = hex("#ffb74d");
// In the SVG's 512 units.
const segments = [[256, 150, 256, 290], [256, 290, 200, 420], [256, 290, 312, 420], [256, 190, 176, 280], [256, 190, 336, 280]];
const LIMB_RADIUS = 15, HEAD_AT = [256, 106, 38];

function distanceToSegment(x, y, [x1, y1, x2, y2]) {
  const dx = x2 - x1, dy = y2 - y1;
  const t = Math.max(0, Math.min(1, ((x - x1) * dx + (y - y1) * dy) / (dx * dx + dy * dy)));
  return Math.hypot(x - (x1 + t * dx), y - (y1 + t * dy));
}

/** Colour at a point (512 units), or null outside the rounded square. */
function shade(x, y, corner) {
  const inset = (v) => Math.max(corner - v, 0, v - (512 - corner));
  if (corner > 0 && Math.hypot(inset(x), inset(y)) > corner) return null;
  if (Math.hypot(x - HEAD_AT[0], y - HEAD_AT[1]) <= HEAD_AT[2]) return HEAD;
  if (segments.some((s) => distanceToSegment(x, y, s) <= LIMB_RADIUS)) return LIMB;
  return BG;
}

function raster(size, corner) {
  const px = Buffer.alloc(size * size * 4);
  const n = 4;
  for (let j = 0; j < size; j++) {
    for (let i = 0; i < size; i++) {
      let r = 0, g = 0, b = 0, a = 0;
      for (let sj = 0; sj < n; sj++) for (let si = 0; si < n; si++) {
        const c = shade(((i + (si + 0.5) / n) * 512) / size, ((j + (sj + 0.5) / n) * 512) / size, corner);
        if (!c) continue;
        r += c[0]; g += c[1]; b += c[2]; a++;
      }
      const o = (j * size + i) * 4;
      if (a) { px[o] = r / a; px[o + 1] = g / a; px[o + 2] = b / a; }
      px[o + 3] = Math.round((255 * a) / (n * n));
    }
  }
  return px;
}

const CRC = new Uint32Array(256).map((_, k) => {
  let c = k;
  for (let i = 0; i < 8; i++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
function crc32(bytes) {
  let c = 0xffffffff;
  for (const byte of bytes) c = CRC[(c ^ byte) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}
function chunk(type, data) {
  const body = Buffer.concat([Buffer.from(type, "ascii"), data]);
  const length = Buffer.alloc(4), crc = Buffer.alloc(4);
  length.writeUInt32BE(data.length);
  crc.writeUInt32BE(crc32(body));
  return Buffer.concat([length, body, crc]);
}
function png(size, rgba) {
  const header = Buffer.alloc(13);
  header.writeUInt32BE(size, 0);
  header.writeUInt32BE(size, 4);
  header.set([8, 6, 0, 0, 0], 8); // 8-bit RGBA, no interlace
  const rows = Buffer.alloc(size * (size * 4 + 1));
  for (let j = 0; j < size; j++) rgba.copy(rows, j * (size * 4 + 1) + 1, j * size * 4, (j + 1) * size * 4);
  return Buffer.concat([Buffer.from([137, 80, 78, 71, 13, 10, 26, 10]), chunk("IHDR", header), chunk("IDAT", deflateSync(rows, { level: 9 })), chunk("IEND", Buffer.alloc(0))]);
}

for (const [name, size, corner] of [["icon-192.png", 192, 96], ["icon-512.png", 512, 96], ["icon-maskable-512.png", 512, 0]]) {
  writeFileSync(out + name, png(size, raster(size, corner)));
}
console.log(`icons written to ${out}`);
