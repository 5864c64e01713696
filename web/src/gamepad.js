// The operator's gamepad as the master device, through the browser's Gamepad
// API. While "use the gamepad" is ticked the page reads
// navigator.getGamepads() every 40 ms and relays each sample to the operator
// node (POST /api/master); the operator node applies its dead-man rule and
// input timeout to them, so a page that stops sending (closed, hidden,
// unticked, the pad unplugged) stops the motion.
//
// The standard layout: the left stick moves x and y, the right stick's
// up/down moves z; LB or RB held is the enabling (dead-man) button; A takes
// over, B hands back and resumes the task, X hands back without resuming,
// Y switches between the stage and the gripper's arm.
import { postJson } from './api.js';

const $ = (id) => document.getElementById(id);
const kPeriodMs = 40;
const kDeadZone = 0.08;  // a stick at rest reads a few hundredths
const kButtons = { a: 0, b: 1, x: 2, y: 3, lb: 4, rb: 5 };

const axis = (pad, i) => {
  const v = pad.axes[i] || 0;
  return Math.abs(v) < kDeadZone ? 0 : Math.max(-1, Math.min(1, v));
};
const pressed = (pad, i) => Boolean(pad.buttons[i] && pad.buttons[i].pressed);

export class GamepadMaster {
  constructor(config, { status }) {
    this.status = status;
    this.available = Boolean(config.operator);
    this.arm = Boolean(config.manipulator);
    // Increasing across reloads of the page: the operator node ignores an older sample.
    this.seq = Date.now() * 1000;
    this.before = {};
    this.presses = {};
    this.inFlight = false;
    $('gamepad-enable').disabled = !this.available;
    $('master-device').querySelector('option[value=arm]').disabled = !this.arm;
    $('master-scale').max = config.max_speed_um_s;
    this.show(this.available ? 'untick to stop using it' : 'no operator node: the gamepad is off');
    if (this.available) setInterval(() => this.tick(), kPeriodMs);
  }

  show(text, s = {}) {
    const el = $('gamepad');
    el.textContent = text;
    el.dataset.inControl = Boolean(s.in_control);
    el.dataset.moving = Boolean(s.moving);
    el.dataset.device = s.device || $('master-device').value;
    el.dataset.lastStop = s.last_stop_reason || '';
  }

  // Presses are edges: kept until a sample carries them to the node.
  notePresses(pad) {
    const now = {};
    for (const [name, i] of Object.entries(kButtons)) now[name] = pressed(pad, i);
    const edge = (name) => now[name] && !this.before[name];
    if (edge('a')) this.presses.take_over = true;
    if (edge('b')) this.presses.hand_back = true, this.presses.resume = true;
    if (edge('x')) this.presses.hand_back = true, this.presses.resume = false;
    if (edge('y') && this.arm) {
      const d = $('master-device');
      d.value = d.value === 'arm' ? 'stage' : 'arm';
    }
    this.before = now;
    return now;
  }

  tick() {
    if (!$('gamepad-enable').checked || this.inFlight) return;
    const pad = [...(navigator.getGamepads ? navigator.getGamepads() : [])].find((p) => p && p.connected);
    if (!pad) return this.show('no gamepad: press a button on it to wake it');
    const held = this.notePresses(pad);
    const sample = {
      seq: ++this.seq,
      vx: axis(pad, 0),
      vy: axis(pad, 1),
      vz: -axis(pad, 3),  // the stick up raises
      dead_man: held.lb || held.rb,
      take_over: Boolean(this.presses.take_over),
      hand_back: Boolean(this.presses.hand_back),
      resume: this.presses.resume !== false,
      device: $('master-device').value,
      scale_um_s: +$('master-scale').value,
      source: pad.id.slice(0, 120),
    };
    this.presses = {};
    this.inFlight = true;
    postJson('/api/master', sample)
      .then((s) => this.show(`${s.in_control ? 'in control' : 'not in control (A takes over)'}, ${s.device}` +
        `${s.moving ? ', moving' : ''}${s.last_stop_reason ? ` — last stop: ${s.last_stop_reason}` : ''}`, s))
      .catch((e) => this.show(`gamepad: ${e.message}`))
      .finally(() => { this.inFlight = false; });
  }
}
