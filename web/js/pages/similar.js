// Similar: a clip and its FindSimilar results playing side by side, in sync, each with its
// distance, the paper's verdict, the joint mapping and the joints left unmatched.
import * as api from '../api.js';
import { SkeletonView, Player } from '../skeleton_view.js';
import { transport } from './clip.js';
import { h, clipLink, parseTags } from '../util.js';
import { clipPicker } from './picker.js';

const MAX_VIEW_POSE_BYTES = 8 << 20;  // per result view: longer clips are sampled with a stride

// The FindSimilar filters (tags, derived clips) and the request fields that carry them
// (FindSimilarRequest.tags, .include_derived).
export const SIMILAR_FILTER_FIELDS = { tags: 'tags', derived: 'include_derived' };

export function buildSimilarRequest(form) {
  const req = { clip_id: form.id, limit: form.limit, rule: form.rule, order: form.order };
  if (SIMILAR_FILTER_FIELDS.tags && Object.keys(form.tags).length) req[SIMILAR_FILTER_FIELDS.tags] = form.tags;
  if (SIMILAR_FILTER_FIELDS.derived) req[SIMILAR_FILTER_FIELDS.derived] = form.derived;
  return req;
}

async function viewPoses(info) {
  const stride = Math.max(1, Math.ceil((info.frames * info.joints * 2 * 12) / MAX_VIEW_POSE_BYTES));
  return api.poses({ clip_id: info.id, stride });
}

export async function similarPage(main, [id]) {
  const query = clipPicker('similar-query', id || '');
  const limit = h('select', { id: 'similar-limit' }, [3, 5, 8, 12].map((n) => h('option', { value: n, selected: n === 5 }, n + ' results')));
  const rule = h('select', { id: 'similar-rule' }, h('option', { value: 'SIMILARITY_RULE_JOINTS' }, 'rule: joints (paper)'),
    h('option', { value: 'SIMILARITY_RULE_CARDINALITY' }, 'rule: cardinality'));
  const order = h('select', { id: 'similar-order' }, h('option', { value: 'SIMILAR_ORDER_DISTANCE' }, 'nearest first'),
    h('option', { value: 'SIMILAR_ORDER_VERDICT_FIRST' }, 'verdict first'));
  const tagFilter = h('input', { id: 'similar-tags', placeholder: 'only tags: key=value', hidden: !SIMILAR_FILTER_FIELDS.tags });
  const derived = h('input', { type: 'checkbox', id: 'similar-derived' });
  const derivedLabel = h('label', { hidden: !SIMILAR_FILTER_FIELDS.derived }, derived, ' include derived clips');
  const go = h('button', { class: 'primary', id: 'similar-go', type: 'submit' }, 'Find similar');
  const grid = h('div', { class: 'grid-views', id: 'similar-results' });
  const transportBox = h('div', {});
  main.append(h('h1', {}, 'Similar motions'),
    h('form', { class: 'toolbar', onsubmit: (e) => { e.preventDefault(); location.hash = '#/similar/' + query.value(); } },
      query.element, limit, rule, order, tagFilter, derivedLabel, go),
    transportBox, grid);

  let views = [], player = null;
  const dispose = () => { if (player) player.stop(); views.forEach((v) => v.dispose()); views = []; };
  if (!id) {
    grid.appendChild(h('p', { class: 'muted' }, 'Pick a clip (type a name) to see its nearest motions.'));
    return { dispose };
  }
  const res = await api.call('FindSimilar', buildSimilarRequest({
    id, limit: +limit.value, rule: rule.value, order: order.value,
    tags: parseTags(tagFilter.value), derived: derived.checked,
  }));
  const q = await api.call('GetClip', { id });
  const entries = [{ clip: q.clip, query: true }, ...res.results];
  const all = await Promise.all(entries.map((e) => viewPoses(e.clip)));
  entries.forEach((e, i) => {
    const box = h('div', { class: 'view3d' });
    const hud = h('div', { class: 'hud' });
    box.appendChild(hud);
    const infoLines = e.query
      ? [h('div', { class: 'title' }, 'query: ', clipLink(e.clip)), h('div', { class: 'muted' }, e.clip.frames + ' frames')]
      : [h('div', { class: 'title' }, (i) + '. ', clipLink(e.clip)),
        h('div', {}, 'distance ', h('b', { class: 'distance' }, e.distance.toFixed(4)), '  ',
          h('span', { class: 'verdict ' + (e.similar ? 'yes' : 'no') }, e.similar ? '✓ similar (paper)' : '✗ not similar'),
          h('span', { class: 'muted' }, '  ΔEC ' + e.delta_energy.toFixed(3))),
        h('div', { class: 'muted' }, 'mapping: ' + e.mapping),
        h('div', { class: 'muted' }, 'unmatched: ' + (e.unmatched_joints.length ? e.unmatched_joints.join(', ') : 'none'))];
    const card = h('div', { class: 'card' + (e.query ? ' query' : ''), 'data-id': e.clip.id }, box, h('div', { class: 'info' }, infoLines));
    grid.appendChild(card);
    const v = new SkeletonView(box, all[i], { interactive: true });
    v.hud = hud;
    views.push(v);
  });
  for (const v of views) v.resize(v.canvas.parentElement.clientWidth, v.canvas.parentElement.clientHeight);
  player = new Player(views);
  const hud0 = views[0].hud;
  transportBox.appendChild(transport(player, views[0], hud0));
  const onTick = player.onTick;
  player.onTick = (p) => {
    onTick(p);
    for (const v of views.slice(1)) v.hud.textContent = 'frame ' + (v.meta.first_frame + v.frame * v.meta.stride + 1);
  };
  window.__mdb.player = player;
  window.__mdb.views = views;
  player.play();
  return { dispose };
}
