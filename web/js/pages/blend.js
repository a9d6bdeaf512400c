// Blend: pick A and B, set the cuts with scrubbers and the window sizes, watch the plain cut
// and the blend side by side (both the engine's: Blend, and Blend with plain_cut), read the
// quality figures and one blended channel curve (the paper's Fig. 4/7), and store the result.
import * as api from '../api.js';
import { SkeletonView, Player } from '../skeleton_view.js';
import { lineChart } from '../charts.js';
import { transport } from './clip.js';
import { clipPicker } from './picker.js';
import { h, clipLink } from '../util.js';

const CURVE_MARGIN = 20;  // frames of the curve before t1 and after t2

// Every channel's name ("Hips.Zrotation"), by column, from GetPoses (64 per call).
async function channelNames(id, count) {
  const calls = [];
  for (let c = 0; c < count; c += 64) {
    const cols = [];
    for (let k = c; k < Math.min(count, c + 64); k++) cols.push(k);
    calls.push(api.poses({ clip_id: id, frame_count: 1, channels: cols }).then((p) => p.meta.channel_names));
  }
  return (await Promise.all(calls)).flat();
}

export async function blendPage(main, _args, params) {
  const state = { a: null, b: null, views: [], player: null, pickViews: [] };
  const pa = clipPicker('blend-a', params.get('a') || '', { placeholder: 'clip A', onPick: (c) => load('a', c.id) });
  const pb = clipPicker('blend-b', params.get('b') || '', { placeholder: 'clip B', onPick: (c) => load('b', c.id) });
  const before = h('input', { id: 'blend-before', type: 'number', min: 1, value: 10, size: 4 });
  const after = h('input', { id: 'blend-after', type: 'number', min: 1, value: 10, size: 4 });
  const align = h('input', { id: 'blend-align', type: 'checkbox', checked: true });
  const preview = h('button', { id: 'blend-preview', class: 'primary' }, 'Preview blend');
  const storeName = h('input', { id: 'blend-name', placeholder: 'name of the stored clip (optional)', size: 30 });
  const store = h('button', { id: 'blend-store', disabled: true }, 'Store result');
  const status = h('span', { id: 'blend-status', class: 'muted' });
  const sides = { a: h('div', { class: 'panel', id: 'side-a' }), b: h('div', { class: 'panel', id: 'side-b' }) };
  const result = h('div', { id: 'blend-result' });
  main.append(h('h1', {}, 'Blend'),
    h('div', { class: 'toolbar' }, 'A', pa.element, h('button', { onclick: () => load('a', pa.value()) }, 'Load'),
      'B', pb.element, h('button', { onclick: () => load('b', pb.value()) }, 'Load')),
    h('div', { class: 'blend-layout' }, sides.a, sides.b),
    h('div', { class: 'toolbar' }, h('label', {}, 'frames before the cut ', before), h('label', {}, 'after ', after),
      h('label', {}, align, ' align roots'), preview, storeName, store, status),
    result);

  async function load(which, id) {
    if (!id) return;
    const got = await api.call('GetClip', { id });  // a clip handle is resolved by the service
    const c = got.clip;
    const poses = await api.poses({ clip_id: c.id });
    const box = h('div', { class: 'view3d' });
    const hud = h('div', { class: 'hud' });
    box.appendChild(hud);
    box.style.height = '260px';
    const defaultCut = which === 'a' ? Math.floor(c.frames * 0.6) : Math.floor(c.frames * 0.2);
    const cut = h('input', { type: 'range', id: 'cut-' + which, min: 0, max: c.frames - 1, value: defaultCut });
    const cutLabel = h('span', { class: 'muted' });
    sides[which].replaceChildren(h('div', { class: 'title' }, which.toUpperCase() + ': ', clipLink(c),
      h('span', { class: 'muted' }, '  ' + c.frames + ' frames')), box,
    h('div', { class: 'controls' }, 'cut', cut, cutLabel));
    if (state[which] && state[which].view) state[which].view.dispose();
    const view = new SkeletonView(box, poses, { interactive: true });
    view.resize(box.clientWidth, box.clientHeight);
    const show = () => {
      view.setFrame(+cut.value);
      cutLabel.textContent = 'frame ' + cut.value;
      hud.textContent = 'cut_' + which + ' = ' + cut.value;
    };
    cut.addEventListener('input', show);
    show();
    state[which] = { clip: c, poses, view, cut };
  }

  async function runPreview() {
    if (!state.a || !state.b) { status.textContent = 'load A and B first'; return; }
    const req = {
      clip_a_id: state.a.clip.id, clip_b_id: state.b.clip.id, cut_a: +state.a.cut.value, cut_b: +state.b.cut.value,
      before: +before.value, after: +after.value, no_align: !align.checked,
    };
    status.className = 'muted';
    status.textContent = 'blending…';
    // The plain cut is the engine's too: the same request with plain_cut.
    let res, plain;
    try {
      [res, plain] = await Promise.all([api.call('Blend', req), api.call('Blend', { ...req, plain_cut: true })]);
    } catch (e) {
      status.className = 'err';
      status.textContent = e.code_name + ': ' + e.message;
      return;
    }
    state.request = req;
    const [blended, cut] = await Promise.all([api.poses({ bvh: res.bvh }), api.poses({ bvh: plain.bvh })]);
    for (const v of state.views) v.dispose();
    if (state.player) state.player.stop();
    const q = res.quality;
    const boxes = ['plain cut', 'blend'].map((t) => {
      const b = h('div', { class: 'view3d' });
      b.style.height = '300px';
      b.appendChild(h('div', { class: 'hud' }, t));
      return b;
    });
    const figures = h('table', { class: 'figures', id: 'blend-quality' },
      h('tr', {}, h('td', {}, 'peak angular acceleration in the window'), h('td', {}, h('b', {}, q.blend_peak.toFixed(0)), ' °/s² blended'),
        h('td', {}, q.cut_peak.toFixed(0) + ' °/s² plain cut')),
      h('tr', {}, h('td', {}, 'whole sources'), h('td', {}, 'A ' + q.source_a_peak.toFixed(0) + ' °/s²'), h('td', {}, 'B ' + q.source_b_peak.toFixed(0) + ' °/s²')),
      h('tr', {}, h('td', {}, 'window in the output'), h('td', {}, `t1 ${res.t1} · t0 ${res.t0} · t2 ${res.t2}`), h('td', {}, res.frames + ' frames')));
    const channelSelect = h('select', { id: 'blend-channel' });
    const curveBox = h('div', { id: 'blend-curve' });
    const transportBox = h('div', {});
    result.replaceChildren(h('div', { class: 'blend-layout' }, ...boxes), transportBox,
      h('h2', {}, 'Quality'), h('div', { class: 'panel' }, figures),
      h('h2', {}, 'Blended channel'), h('div', { class: 'panel' }, h('div', { class: 'toolbar' }, channelSelect), curveBox));
    state.views = [new SkeletonView(boxes[0], cut), new SkeletonView(boxes[1], blended)];
    for (const v of state.views) v.resize(boxes[0].clientWidth, boxes[0].clientHeight);
    state.player = new Player(state.views);
    transportBox.appendChild(transport(state.player, state.views[1], boxes[1].querySelector('.hud')));
    window.__mdb.player = state.player;
    window.__mdb.views = state.views;
    state.player.seek(Math.max(0, res.t1 - CURVE_MARGIN) * res.frame_time);
    state.player.play();
    store.disabled = false;
    status.textContent = 'previewed';
    window.__mdb.blend = res;

    const names = await channelNames(state.a.clip.id, state.a.clip.channels);
    const rotations = names.map((n, i) => [n, i]).filter(([n]) => /rotation$/.test(n));
    channelSelect.replaceChildren(...rotations.map(([n, i]) => h('option', { value: i }, n)));
    const draw = () => curve(+channelSelect.value, names[+channelSelect.value], res, req, plain.bvh, curveBox);
    channelSelect.addEventListener('change', draw);
    // Default: the rotation channel that changes most across the cut.
    const pick = await biggestStep(rotations.map(([, i]) => i), req);
    if (pick >= 0) channelSelect.value = pick;
    await draw();
  }

  async function biggestStep(cols, req) {
    const chunk = async (part) => {
      const [pa, pb] = await Promise.all([
        api.poses({ clip_id: req.clip_a_id, first_frame: req.cut_a, frame_count: 1, channels: part }),
        api.poses({ clip_id: req.clip_b_id, first_frame: req.cut_b, frame_count: 1, channels: part })]);
      return part.map((c, k) => [c, Math.abs(pa.meta.channel_values[k] - pb.meta.channel_values[k]) % 360]);
    };
    const parts = [];
    for (let i = 0; i < cols.length; i += 64) parts.push(cols.slice(i, i + 64));
    const steps = (await Promise.all(parts.map(chunk))).flat().map(([c, d]) => [c, Math.min(d, 360 - d)]);
    steps.sort((x, y) => y[1] - x[1]);
    return steps.length ? steps[0][0] : -1;
  }

  async function curve(col, name, res, req, cutBvh, box) {
    const lo = Math.max(0, res.t1 - CURVE_MARGIN), hi = Math.min(res.frames - 1, res.t2 + CURVE_MARGIN);
    const aHi = Math.min(hi, state.a.clip.frames - 1);
    const bLo = Math.max(lo, res.t0 - req.cut_b), bHi = Math.min(hi, res.t0 + state.b.clip.frames - 1 - req.cut_b);
    const around = (bvh) => api.poses({ bvh, first_frame: lo, frame_count: hi - lo + 1, channels: [col] });
    const [pa, pb, pblend, pcut] = await Promise.all([
      api.poses({ clip_id: req.clip_a_id, first_frame: lo, frame_count: aHi - lo + 1, channels: [col] }),
      api.poses({ clip_id: req.clip_b_id, first_frame: req.cut_b + bLo - res.t0, frame_count: bHi - bLo + 1, channels: [col] }),
      around(res.bvh), around(cutBvh)]);
    const series = (p, x0) => p.meta.channel_values.map((v, i) => [x0 + i, v]);
    // The blend first, under the others: it equals A before t1 and B after t2.
    box.replaceChildren(lineChart([
      { name: 'blend', cls: 'blend', points: series(pblend, lo) },
      { name: 'A ' + name, cls: 'a', points: series(pa, lo) },
      { name: 'B', cls: 'b', points: series(pb, bLo) },
      { name: 'plain cut', cls: 'cut', points: series(pcut, lo) },
    ], [{ x: res.t1, label: 't1' }, { x: res.t0, label: 't0' }, { x: res.t2, label: 't2' }],
    { width: 900, height: 260, xLabel: 'output frame', yLabel: 'degrees' }));
  }

  preview.addEventListener('click', runPreview);
  store.addEventListener('click', async () => {
    try {
      const res = await api.call('Blend', { ...state.request, store: true, omit_bvh: true, store_name: storeName.value });
      status.className = 'ok';
      status.replaceChildren('stored ', h('a', { id: 'blend-stored', href: '#/clip/' + res.stored_clip_id }, res.stored_clip_id.slice(0, 12)),
        res.created ? '' : ' (already stored)');
    } catch (e) {
      status.className = 'err';
      status.textContent = e.code_name + ': ' + e.message;
    }
  });
  if (params.get('a')) await load('a', params.get('a'));
  if (params.get('b')) await load('b', params.get('b'));
  return {
    dispose() {
      if (state.player) state.player.stop();
      for (const v of [...state.views, state.a && state.a.view, state.b && state.b.view]) if (v) v.dispose();
    },
  };
}
