// Keeps the demo usable offline after the first visit: the app shell and the WebAssembly module,
// from the network when it answers (refreshing the cache), else from the cache.
const CACHE = 'seamark-demo-v1';
const FILES = ['./', 'index.html', 'app.js', 'worker.js', 'style.css', 'pkg/seamark_web.js', 'pkg/seamark_web_bg.wasm'];

self.addEventListener('install', (e) => {
  e.waitUntil(caches.open(CACHE).then((c) => c.addAll(FILES)).then(() => self.skipWaiting()));
});
self.addEventListener('activate', (e) => { e.waitUntil(self.clients.claim()); });
self.addEventListener('fetch', (e) => {
  if (e.request.method !== 'GET') return;
  e.respondWith(
    fetch(e.request)
      .then((r) => {
        const copy = r.clone();
        caches.open(CACHE).then((c) => c.put(e.request, copy));
        return r;
      })
      .catch(() => caches.match(e.request)),
  );
});
