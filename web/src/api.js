// The web node's HTTP API (docs/web.md). Same origin, so the token cookie
// the node set when the page was opened with ?token=... rides along.
export async function getJson(path) {
  const r = await fetch(path, { cache: 'no-store' });
  if (!r.ok) throw new Error(`${path}: ${r.status} ${await r.text()}`);
  return r.json();
}

export async function postJson(path, body = {}) {
  const r = await fetch(path, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  const text = await r.text();
  let reply;
  try { reply = JSON.parse(text); } catch { reply = { error: text }; }
  if (!r.ok) throw new Error(reply.error || `${path}: ${r.status}`);
  return reply;
}

export const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));
