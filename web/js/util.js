// DOM helpers shared by the pages.
export function h(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else if (k === 'class') e.className = v;
    else e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    e.appendChild(typeof c === 'string' || typeof c === 'number' ? document.createTextNode(String(c)) : c);
  }
  return e;
}

export function tags(map) {
  return Object.entries(map || {}).sort().map(([k, v]) => h('span', { class: 'tag' }, k + '=' + v));
}

export function seconds(s) { return (+s).toFixed(2) + ' s'; }

export function clipLink(info) { return h('a', { href: '#/clip/' + encodeURIComponent(info.id) }, info.name); }

// "k=v, k2=v2" -> {k: v, k2: v2} (empty parts ignored).
export function parseTags(text) {
  const out = {};
  for (const part of text.split(',').map((s) => s.trim()).filter(Boolean)) {
    const i = part.indexOf('=');
    if (i > 0) out[part.slice(0, i).trim()] = part.slice(i + 1).trim();
  }
  return out;
}

// The fields of a JointSignature's limits as numbers (proto3 JSON writes infinity as a string).
export function num(v) { return typeof v === 'string' ? Number(v) : v || 0; }
export function fmt(v, digits = 3) {
  const x = num(v);
  return Number.isFinite(x) ? x.toPrecision(digits) : (x > 0 ? '∞' : '−∞');
}
