// Tracking plot of one view: the first target's centre (x and y, pixels)
// over the last minute, from the frames' telemetry.
import uPlot from 'uplot';

const kKeepSeconds = 60;

export class TrackPlot {
  constructor(element, view) {
    this.t = [];
    this.x = [];
    this.y = [];
    this.lastDraw = 0;
    this.chart = new uPlot({
      width: 300,
      height: 120,
      legend: { show: true },
      scales: { x: { time: false }, y: { range: [0, Math.max(view.size_px[0], view.size_px[1])] } },
      axes: [{ stroke: '#aaa', size: 24 }, { stroke: '#aaa', size: 36 }],
      series: [{ label: 's' }, { label: 'x px', stroke: '#69f0ae' }, { label: 'y px', stroke: '#ffab40' }],
    }, [[], [], []], element);
    new ResizeObserver(() => this.chart.setSize({ width: element.clientWidth || 300, height: 120 })).observe(element);
  }

  add(meta) {
    const t = meta.time_s ?? performance.now() / 1000;
    const target = (meta.targets || []).find((x) => x.found !== false);
    this.t.push(t);
    this.x.push(target ? target.center_px[0] : null);
    this.y.push(target ? target.center_px[1] : null);
    while (this.t.length && this.t[0] < t - kKeepSeconds) this.t.shift(), this.x.shift(), this.y.shift();
    const now = performance.now();
    if (now - this.lastDraw > 500) {  // a plot redraw per frame would cost more than the frame
      this.lastDraw = now;
      const t0 = this.t[this.t.length - 1];
      this.chart.setData([this.t.map((v) => v - t0), this.x, this.y]);
    }
  }
}
