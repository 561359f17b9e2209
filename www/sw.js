// Service worker: precaches the app shell, the wasm package (the model weights are inside the
// .wasm) and the vendored three.js / fflate, so a reload with no network still runs (the add-ons,
// the image encoder and the feedback loop's encoder, fetched only when used, are kept once fetched). Same-origin
// GETs go to the network first (so an update shows at once) and fall back to the cache; the
// relay (/api/) is never cached.
const CACHE = "ego4o-v4";
const SHELL = [
  "./",
  "index.html",
  "style.css",
  "app.js",
  "capture.js",
  "sources.js",
  "relay.js",
  "recording.js",
  "view.js",
  "describe.js",
  "doing.js",
  "camera.js",
  "manifest.webmanifest",
  "icons/icon.svg",
  "icons/icon-192.png",
  "icons/icon-512.png",
  "icons/icon-maskable-512.png",
  "vendor/three/three.module.js",
  "vendor/three/three.core.js",
  "vendor/three/addons/controls/OrbitControls.js",
  "vendor/fflate/browser.js",
  "/pkg/ego4o.js",
  "/pkg/ego4o_bg.wasm",
];
/** Cached when present, not required (scripts/build-www makes it only when the data is there). */
const OPTIONAL = ["demo/demo.json"];

const url = (path) => new URL(path, self.registration.scope).href;

self.addEventListener("install", (event) => {
  event.waitUntil((async () => {
    const cache = await caches.open(CACHE);
    await cache.addAll(SHELL.map((p) => new Request(url(p), { cache: "reload" })));
    await Promise.all(OPTIONAL.map((p) => cache.add(new Request(url(p), { cache: "reload" })).catch(() => {})));
    await self.skipWaiting();
  })());
});

self.addEventListener("activate", (event) => {
  event.waitUntil((async () => {
    for (const key of await caches.keys()) if (key !== CACHE) await caches.delete(key);
    await self.clients.claim();
  })());
});

self.addEventListener("fetch", (event) => {
  const request = event.request;
  if (request.method !== "GET") return;
  const target = new URL(request.url);
  if (target.origin !== self.location.origin || target.pathname.startsWith("/api/") || target.pathname === "/health") return;
  event.respondWith((async () => {
    const cache = await caches.open(CACHE);
    try {
      const response = await fetch(request);
      if (response.ok && response.type === "basic") {
        // A navigation with a query string is stored as the page itself.
        const key = request.mode === "navigate" ? url("./") : request;
        cache.put(key, response.clone()).catch(() => {});
      }
      return response;
    } catch (error) {
      const cached = await cache.match(request, { ignoreSearch: request.mode === "navigate" })
        ?? (request.mode === "navigate" ? await cache.match(url("./")) : undefined);
      if (cached) return cached;
      throw error;
    }
  })());
});

// The page asks whether everything is stored: { complete, missing }.
self.addEventListener("message", (event) => {
  if (event.data?.type !== "status" || !event.ports[0]) return;
  event.waitUntil((async () => {
    const cache = await caches.open(CACHE);
    const missing = [];
    for (const p of SHELL) if (!(await cache.match(url(p)))) missing.push(p);
    event.ports[0].postMessage({ complete: missing.length === 0, missing, cache: CACHE });
  })());
});
