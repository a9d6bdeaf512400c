// The viewer's shell: the token box, the refusal banner and the hash router
// (#/library, #/clip/<id>, #/similar/<id>, #/blend?a=<id>&b=<id>, #/upload).
import * as api from './api.js';
import { libraryPage } from './pages/library.js';
import { clipPage } from './pages/clip.js';
import { similarPage } from './pages/similar.js';
import { blendPage } from './pages/blend.js';
import { uploadPage } from './pages/upload.js';

const pages = { library: libraryPage, clip: clipPage, similar: similarPage, blend: blendPage, upload: uploadPage };
let current = null;  // {dispose()} of the page on screen

// Exposed for the browser tests and for looking around in the console.
window.__mdb = { timing: {}, player: null, views: [] };

function banner(text) {
  const b = document.getElementById('banner');
  b.hidden = !text;
  b.textContent = text || '';
}

function showTokenState() {
  document.getElementById('token-state').textContent = api.token() ? 'token set' : 'no token';
}

async function route() {
  if (current && current.dispose) current.dispose();
  current = null;
  window.__mdb.player = null;
  window.__mdb.views = [];
  banner('');
  const hash = location.hash.replace(/^#\/?/, '') || 'library';
  const [path, query] = hash.split('?');
  const [name, ...rest] = path.split('/');
  const params = new URLSearchParams(query || '');
  for (const a of document.querySelectorAll('nav a')) a.classList.toggle('active', a.dataset.page === name);
  const main = document.getElementById('main');
  main.replaceChildren();
  const page = pages[name] || pages.library;
  try {
    current = await page(main, rest.map(decodeURIComponent), params);
  } catch (e) {
    showError(main, e);
  }
}

export function showError(container, e) {
  const p = document.createElement('p');
  p.className = 'err page-error';
  p.textContent = (e.code_name ? e.code_name + ': ' : '') + e.message;
  container.appendChild(p);
}

window.addEventListener('mdb-unauthenticated', (ev) => {
  banner('Refused: ' + ev.detail.message + ' — enter a token above.');
  document.body.classList.add('refused');
});

document.getElementById('token-form').addEventListener('submit', (ev) => {
  ev.preventDefault();
  const input = document.getElementById('token-input');
  api.setToken(input.value.trim());
  input.value = '';
  document.body.classList.remove('refused');
  showTokenState();
  route();
});

window.addEventListener('hashchange', route);
showTokenState();
route();
