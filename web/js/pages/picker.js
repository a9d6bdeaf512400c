// A clip chooser: type a name prefix, pick from ListClips' matches (or paste an id).
import * as api from '../api.js';
import { h } from '../util.js';

export function clipPicker(id, initial, { placeholder = 'clip name or id', onPick = () => {} } = {}) {
  const input = h('input', { id, placeholder, value: initial, size: 34, autocomplete: 'off' });
  const list = h('ul', { hidden: true });
  let chosen = initial;
  let seq = 0;
  input.addEventListener('input', async () => {
    chosen = input.value.trim();
    const mine = ++seq;
    if (!chosen) { list.hidden = true; return; }
    try {
      const res = await api.call('ListClips', { page_size: 12, name_prefix: chosen });
      if (mine !== seq) return;
      list.replaceChildren(...res.clips.map((c) => h('li', {
        'data-id': c.id,
        onmousedown: () => { chosen = c.id; input.value = c.id; list.hidden = true; onPick(c); },
      }, c.name, h('span', { class: 'id' }, '  ' + c.id.slice(0, 10) + '  ' + c.frames + ' f'))));
      list.hidden = !res.clips.length;
    } catch (e) { list.hidden = true; }
  });
  input.addEventListener('blur', () => setTimeout(() => { list.hidden = true; }, 150));
  return { element: h('span', { class: 'picker' }, input, list), value: () => chosen, input };
}
