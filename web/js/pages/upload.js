// Upload: drop files or a folder (or choose them); each .bvh file is one UploadClip call, with
// its own progress bar and, when refused, the server's message (BVH errors read "LINE:COL: ...").
import * as api from '../api.js';
import { h, parseTags } from '../util.js';

const PARALLEL = 3;

// Every file under a dropped entry (folders walked recursively), with its relative path.
async function entryFiles(entry, prefix = '') {
  if (entry.isFile) return [await new Promise((ok, bad) => entry.file((f) => ok({ file: f, path: prefix + f.name }), bad))];
  const reader = entry.createReader();
  const out = [];
  for (;;) {
    const batch = await new Promise((ok, bad) => reader.readEntries(ok, bad));
    if (!batch.length) break;
    for (const e of batch) out.push(...(await entryFiles(e, prefix + entry.name + '/')));
  }
  return out;
}

export async function uploadPage(main) {
  const drop = h('div', { class: 'drop', id: 'drop' }, h('div', {}, 'Drop .bvh files or a folder here'),
    h('div', { class: 'muted' }, 'or'));
  const pick = h('input', { type: 'file', id: 'upload-files', multiple: true, accept: '.bvh' });
  const pickDir = h('input', { type: 'file', id: 'upload-folder', webkitdirectory: true });
  drop.append(h('div', { class: 'toolbar' }, h('label', {}, 'files ', pick), h('label', {}, 'folder ', pickDir)));
  const tagInput = h('input', { id: 'upload-tags', placeholder: 'tags for every file: key=value, ...', size: 40 });
  const list = h('div', { class: 'files', id: 'upload-list' });
  const summary = h('div', { class: 'muted', id: 'upload-summary' });
  main.append(h('h1', {}, 'Upload'), h('div', { class: 'toolbar' }, tagInput), drop, summary, list);

  const queue = [];
  let running = 0, done = 0, failed = 0, total = 0;

  function add(items) {
    for (const { file, path } of items) {
      if (!/\.bvh$/i.test(file.name)) continue;
      const bar = h('progress', { max: 1, value: 0 });
      const state = h('span', { class: 'muted state' }, 'waiting');
      const row = h('div', { class: 'file-row', 'data-name': file.name }, h('span', {}, path), bar, state);
      list.appendChild(row);
      queue.push({ file, name: file.name, bar, state, row });
      total++;
    }
    pump();
  }

  function pump() {
    summary.textContent = `${done} stored, ${failed} failed, ${total - done - failed} to go`;
    while (running < PARALLEL && queue.length) {
      const job = queue.shift();
      running++;
      job.state.textContent = 'sending';
      const tagList = Object.entries(parseTags(tagInput.value)).map(([k, v]) => k + '=' + v);
      api.upload(job.file, job.name, tagList, (f) => { job.bar.value = f; })
        .then((res) => {
          job.bar.value = 1;
          job.state.className = 'ok state';
          job.state.replaceChildren(res.created ? 'stored ' : 'already stored ',
            h('a', { href: '#/clip/' + res.id }, res.id.slice(0, 12)));
          job.row.dataset.status = 'ok';
          done++;
        })
        .catch((e) => {
          job.state.className = 'err state';
          job.state.textContent = e.code_name + ': ' + e.message;
          job.row.dataset.status = 'error';
          failed++;
        })
        .finally(() => { running--; pump(); });
    }
  }

  drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('over'); });
  drop.addEventListener('dragleave', () => drop.classList.remove('over'));
  drop.addEventListener('drop', async (e) => {
    e.preventDefault();
    drop.classList.remove('over');
    const entries = [...e.dataTransfer.items].map((i) => i.webkitGetAsEntry && i.webkitGetAsEntry()).filter(Boolean);
    if (entries.length) add((await Promise.all(entries.map((en) => entryFiles(en)))).flat());
    else add([...e.dataTransfer.files].map((f) => ({ file: f, path: f.name })));
  });
  pick.addEventListener('change', () => { add([...pick.files].map((f) => ({ file: f, path: f.name }))); pick.value = ''; });
  pickDir.addEventListener('change', () => {
    add([...pickDir.files].map((f) => ({ file: f, path: f.webkitRelativePath || f.name })));
    pickDir.value = '';
  });
  return {};
}
