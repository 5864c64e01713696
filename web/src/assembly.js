// Pick and place from the page: with a part selected, Assemble, then a click
// on the part in the low zoom and (unless a site is chosen) a click on the
// goal; the vision node runs the assembly. Its legs are listed as they run,
// and its planned and executed paths are drawn over every view.
const $ = (id) => document.getElementById(id);

export class AssemblyPanel {
  // startTask(path, body) starts a task and follows it (main.js).
  constructor(config, { status, selectedPart, startTask }) {
    this.status = status;
    this.selectedPart = selectedPart;
    this.startTask = startTask;
    this.step = 'idle';  // idle, part (waiting for the part's click), goal (for the goal's)
    for (const s of config.sites || []) {
      const o = document.createElement('option');
      o.value = s.name;
      o.textContent = `${s.name} (${s.x_um}, ${s.y_um}) µm, ${s.angle_deg}°`;
      $('assemble-site').append(o);
    }
    $('assemble').addEventListener('click', () => this.begin());
  }

  hint(text) {
    $('assemble-hint').textContent = text;
    $('assemble-hint').dataset.step = this.step;
  }

  begin() {
    if (!this.selectedPart()) return this.status('select a part first');
    this.step = 'part';
    this.hint(`click ${this.selectedPart()} in the low zoom`);
  }

  // A click in the low zoom while picking: true when it was the panel's.
  click(view, x, y) {
    if (this.step === 'part') {
      this.part = { view, x_px: x, y_px: y };
      const site = $('assemble-site').value;
      if (site) return this.send({ site }), true;
      this.step = 'goal';
      this.hint('click the goal in the low zoom');
      return true;
    }
    if (this.step === 'goal') {
      this.send({ goal_view: view, goal_x_px: x, goal_y_px: y, angle_deg: +$('assemble-angle').value });
      return true;
    }
    return false;
  }

  send(goal) {
    this.step = 'idle';
    this.hint('');
    this.startTask('assemble', '/api/assemble', { ...this.part, ...goal });
  }
}

// An assembly's status: the legs (done, and the one running) and its paths over the views.
export function showAssembly(t, views) {
  const legs = $('legs');
  const items = (t.legs || []).map((l) => {
    const li = document.createElement('li');
    li.dataset.leg = l.name;
    li.dataset.ok = l.ok;
    li.textContent = `${l.name} ${(+l.time_s).toFixed(1)} s${l.ok ? '' : ': ' + l.why}`;
    return li;
  });
  if (t.state === 'running' && t.leg) {
    const li = document.createElement('li');
    li.dataset.leg = t.leg;
    li.className = 'running';
    li.textContent = `${t.leg}…`;
    items.push(li);
  }
  legs.replaceChildren(...items);
  legs.dataset.state = t.state;
  const paths = { planned: t.planned_path || [], executed: t.executed_path || [] };
  for (const v of views) v.setPaths(paths);
  const r = t.result || {};
  if (t.state === 'running') return `${t.part}: assembling… ${t.leg || ''}`;
  const vision = r.placement_error_um === null || r.placement_error_um === undefined ? '' :
    `, ${(+r.placement_error_um).toFixed(2)} µm and ${(+r.angle_error_deg).toFixed(2)}° off the goal`;
  const truth = r.truth_error_um === null || r.truth_error_um === undefined ? '' :
    ` (truth ${(+r.truth_error_um).toFixed(2)} µm, ${(+r.truth_angle_error_deg).toFixed(2)}°)`;
  return `${t.part}: ${t.state}${vision}${truth} in ${(+(r.time_s || 0)).toFixed(1)} s${t.reason ? ` (${t.reason})` : ''}`;
}
