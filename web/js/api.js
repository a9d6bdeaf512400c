// The daemon's HTTP API (server/web_http.h): every call is a MotionDb gRPC method, with the
// token kept in sessionStorage and sent as "Authorization: Bearer <secret>".

const TOKEN_KEY = 'motiondb.token';

export function token() { return sessionStorage.getItem(TOKEN_KEY) || ''; }
export function setToken(secret) {
  if (secret) sessionStorage.setItem(TOKEN_KEY, secret);
  else sessionStorage.removeItem(TOKEN_KEY);
}

function headers(extra = {}) {
  const h = { ...extra };
  if (token()) h.Authorization = 'Bearer ' + token();
  return h;
}

// A refused or failed call: code_name is the gRPC code ("PERMISSION_DENIED"), message the
// server's text (BVH errors start with "LINE:COL:").
export class ApiError extends Error {
  constructor(status, body) {
    super(body.message || ('HTTP ' + status));
    this.status = status;
    this.code_name = body.code_name || 'UNKNOWN';
  }
}

async function fail(res) {
  let body = {};
  try { body = await res.json(); } catch (e) { body = { message: 'HTTP ' + res.status }; }
  const err = new ApiError(res.status, body);
  if (res.status === 401) window.dispatchEvent(new CustomEvent('mdb-unauthenticated', { detail: err }));
  throw err;
}

// A unary method: call('ListClips', {page_size: 50}) -> the response message as JSON.
export async function call(method, request = {}) {
  const res = await fetch('/api/v1/' + method, {
    method: 'POST', headers: headers({ 'Content-Type': 'application/json' }),
    body: JSON.stringify(request),
  });
  if (!res.ok) await fail(res);
  return res.json();
}

// GetPoses: {meta (the response without positions), positions: Float32Array F x P x 3}.
export async function poses(request) {
  const res = await fetch('/api/v1/GetPoses', {
    method: 'POST', headers: headers({ 'Content-Type': 'application/json' }),
    body: JSON.stringify(request),
  });
  if (!res.ok) await fail(res);
  const buf = await res.arrayBuffer();
  const n = new DataView(buf).getUint32(0, true);
  const meta = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const positions = new Float32Array(buf, 4 + n);
  meta.points = meta.joint_count + meta.end_site_count;
  return { meta, positions };
}

// UploadClip of one file; onProgress(fraction sent). Resolves to UploadClipResponse.
export function upload(file, name, tags, onProgress) {
  return new Promise((resolve, reject) => {
    const q = new URLSearchParams({ name });
    for (const t of tags) q.append('tag', t);
    const xhr = new XMLHttpRequest();
    xhr.open('POST', '/api/v1/UploadClip?' + q.toString());
    for (const [k, v] of Object.entries(headers({ 'Content-Type': 'application/octet-stream' }))) {
      xhr.setRequestHeader(k, v);
    }
    xhr.upload.onprogress = (e) => { if (e.lengthComputable) onProgress(e.loaded / e.total); };
    xhr.onload = () => {
      let body = {};
      try { body = JSON.parse(xhr.responseText); } catch (e) { body = { message: xhr.responseText }; }
      if (xhr.status === 200) resolve(body); else reject(new ApiError(xhr.status, body));
    };
    xhr.onerror = () => reject(new ApiError(0, { message: 'network error' }));
    xhr.send(file);
  });
}

// DownloadClip: saves the BVH as the browser's download.
export async function download(id) {
  const res = await fetch('/api/v1/DownloadClip?id=' + encodeURIComponent(id), { headers: headers() });
  if (!res.ok) await fail(res);
  const cd = res.headers.get('Content-Disposition') || '';
  const m = /filename="([^"]+)"/.exec(cd);
  const url = URL.createObjectURL(await res.blob());
  const a = document.createElement('a');
  a.href = url;
  a.download = m ? m[1] : id + '.bvh';
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

// Bytes as base64 (proto3 JSON's form of a bytes field) and back.
export function base64ToBytes(b64) {
  const s = atob(b64);
  const out = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
  return out;
}
