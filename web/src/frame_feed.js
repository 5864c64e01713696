// Every view's frames by one long poll: GET /api/frames?after=SEQ answers
// with each view's newest JPEG once a frame newer than SEQ has come, back to
// back, with their overlay data and byte counts in the X-Multiscope-Frames
// header (docs/web.md). The page asks again only when it has drawn the last
// set, so a slow browser never builds a queue; one request per set, not one
// per view, keeps the browser's cost per frame low.
import { getJson, sleep } from './api.js';

// A frame that waited in the web node longer than this is passed over for
// the next one: the page draws what the camera saw last, not what it saw
// a frame ago.
const kMaxAgeMs = 10;

// The frame set's pictures: one slice of the reply per view (null when the view sent none).
function slices(blob, views) {
  let offset = 0;
  return views.map((meta) => {
    const bytes = meta.bytes || 0;
    const part = bytes ? blob.slice(offset, offset + bytes, 'image/jpeg') : null;
    offset += bytes;
    return part;
  });
}

// Pacing. A page that asks for frames as fast as it can draw them takes
// every core it can get, and then each frame waits behind the others. So the
// page watches its own part of each frame's delay (the request out to the
// set drawn, less the time the web node held the request for a new frame:
// the trip, the reading, the decoding, the drawing). The least of it over
// the last ten seconds is its base (the trip and the work itself); what its
// running mean adds to the base is waiting, for the CPU mostly. Each
// millisecond of waiting above kWaitTargetMs leaves kGapPerWaitMs of gap
// before the next request. Pages on one host wait alike, so they slow
// alike; on an idle host a page runs at the camera's rate, and a far page's
// longer trip is in its base, not counted as waiting. Only the page's own
// clock: a remote page's clock need not agree with the camera's.
const kWaitTargetMs = 8;
const kGapPerWaitMs = 3;
const kMaxGapMs = 500;
const kBaseSeconds = 10;

export class FramePacer {
  constructor() {
    this.own_delay_ms = undefined;  // running mean
    this.base_ms = 0;
    this.gap_ms = 0;   // before the next request
    this.minima = [];  // {second, ms}: the least own delay of each of the last seconds
  }

  // One set's own delay, at the page's clock `now_ms`.
  add(own_delay_ms, now_ms) {
    this.own_delay_ms = this.own_delay_ms === undefined ? own_delay_ms : this.own_delay_ms + 0.1 * (own_delay_ms - this.own_delay_ms);
    this.base_ms = this.base(own_delay_ms, now_ms);
    const waiting_ms = this.own_delay_ms - this.base_ms;
    this.gap_ms = Math.min(kMaxGapMs, Math.max(0, kGapPerWaitMs * (waiting_ms - kWaitTargetMs)));
  }

  base(own_delay_ms, now_ms) {
    const second = Math.floor(now_ms / 1000);
    const last = this.minima[this.minima.length - 1];
    if (last?.second === second) last.ms = Math.min(last.ms, own_delay_ms);
    else this.minima.push({ second, ms: own_delay_ms });
    while (this.minima[0].second <= second - kBaseSeconds) this.minima.shift();
    return Math.min(...this.minima.map((m) => m.ms));
  }
}

const afterSet = (views) => {
  for (const v of views) v.afterSet();
};

// Feeds `views` (LiveView, by index) for ever; errors go to onStatus.
export async function runFrameFeed(views, onStatus, pacer = new FramePacer()) {
  let seq = 0;
  for (;;) {
    try {
      // The last set's charts and numbers: in the gap, or while the next set comes.
      const gap_ms = pacer.gap_ms;
      if (gap_ms > 0) afterSet(views), await sleep(gap_ms);
      const asked = performance.now();
      const reply = fetch(`/api/frames?after=${seq}&max_age_ms=${kMaxAgeMs}`, { cache: 'no-store' });
      if (!(gap_ms > 0)) afterSet(views);
      const r = await reply;
      if (r.status === 204) continue;  // no new frame within the node's wait
      if (!r.ok) throw new Error(`frames: ${r.status} ${await r.text()}`);
      const set = JSON.parse(r.headers.get('X-Multiscope-Frames') || '{"views": []}');
      const parts = slices(await r.blob(), set.views);
      const bitmaps = await Promise.all(parts.map((p) => p && createImageBitmap(p)));
      set.views.forEach((meta, i) => {
        if (meta.seq > 0 && views[i]) views[i].show(bitmaps[i], meta);
        else bitmaps[i]?.close();
      });
      seq = Math.max(seq, ...set.views.map((m) => m.seq || 0));
      pacer.add(performance.now() - asked - (set.held_ms || 0), Date.now());
    } catch (e) {
      onStatus(e.message, true);
      await sleep(500);
    }
  }
}

// Histograms change slower than the eye reads them: all views' in one
// request, a few times a second.
export async function runHistogramFeed(views, onStatus) {
  for (;;) {
    try {
      const { views: histograms } = await getJson('/api/histograms');
      for (const h of histograms) views[h.view]?.showHistogram(h);
    } catch (e) {
      onStatus(e.message, true);
    }
    await sleep(200);
  }
}
