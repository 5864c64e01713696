// The page's pacing of its frame requests (web/src/frame_feed.js), fed the
// delays a page measures: an idle host leaves no gap, waiting for the CPU
// opens one in proportion and it closes again, and a far page's longer
// trip (its base) is not taken for waiting.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { FramePacer } from '../../web/src/frame_feed.js';

// `seconds` of sets at `rate` per second, each with the page's own delay delay_ms(t); the pacer's last gap.
function feed(pacer, { from_s = 0, seconds, rate = 20, delay_ms }) {
  for (let k = 0; k < seconds * rate; ++k) {
    const t_s = from_s + k / rate;
    pacer.add(delay_ms(t_s, k), t_s * 1000);
  }
  return pacer.gap_ms;
}

const jitter = (base, spread) => (t, k) => base + spread * Math.sin(k * 1.7);

test('on an idle host the page asks for every frame', () => {
  const pacer = new FramePacer();
  assert.equal(feed(pacer, { seconds: 30, rate: 30, delay_ms: jitter(15, 2) }), 0);
});

test('waiting for the CPU opens a gap in proportion, and it closes when the waiting ends', () => {
  const pacer = new FramePacer();
  feed(pacer, { seconds: 5, delay_ms: jitter(15, 2) });
  // 30 ms more per set than the base: 3 ms of gap for each of the 22 above the 8 allowed.
  const gap = feed(pacer, { from_s: 5, seconds: 3, delay_ms: jitter(45, 2) });
  assert.ok(gap > 50 && gap < 80, `gap ${gap} ms for 30 ms of waiting`);
  const more = feed(pacer, { from_s: 8, seconds: 2, delay_ms: jitter(95, 2) });
  assert.ok(more > gap, `more waiting, a longer gap (${more} ms)`);
  assert.ok(more <= 500, 'never more than half a second');
  assert.equal(feed(pacer, { from_s: 10, seconds: 3, delay_ms: jitter(15, 2) }), 0, 'no waiting, no gap');
});

test("a far page's trip is its base, not waiting", () => {
  const pacer = new FramePacer();
  assert.equal(feed(pacer, { seconds: 20, delay_ms: jitter(80, 3) }), 0);
});

test('a lasting change of the trip becomes the base within ten seconds', () => {
  const pacer = new FramePacer();
  feed(pacer, { seconds: 5, delay_ms: jitter(15, 1) });
  assert.ok(feed(pacer, { from_s: 5, seconds: 2, delay_ms: jitter(60, 1) }) > 0, 'at first it is waiting');
  assert.equal(feed(pacer, { from_s: 7, seconds: 12, delay_ms: jitter(60, 1) }), 0, 'then the base');
});
