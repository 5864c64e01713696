// A camera's 256-bin grey-level histogram as a uPlot bar chart, with the
// black and white references drawn as vertical lines.
import uPlot from 'uplot';

const levelsX = Array.from({ length: 256 }, (_, g) => g);

export class HistogramChart {
  constructor(element, index) {
    this.element = element;
    this.black = 0;
    this.white = 255;
    this.chart = new uPlot({
      width: 300,
      height: 120,
      legend: { show: false },
      cursor: { show: false },
      scales: { x: { time: false, range: [0, 255] }, y: { range: (u, lo, hi) => [0, Math.max(hi, 1)] } },
      axes: [{ stroke: '#aaa', grid: { show: false }, size: 24 }, { show: false }],
      series: [{}, { stroke: '#4fc3f7', fill: 'rgba(79,195,247,0.5)', paths: uPlot.paths.bars({ size: [1, Infinity], gap: 0 }), points: { show: false } }],
      hooks: { draw: [(u) => this.drawLevels(u)] },
    }, [levelsX, new Array(256).fill(0)], element);
    new ResizeObserver(() => this.chart.setSize({ width: element.clientWidth || 300, height: 120 })).observe(element);
    element.dataset.index = index;
  }

  setBins(bins, seq) {
    const total = bins.reduce((a, b) => a + b, 0) || 1;
    let mean = 0;
    bins.forEach((n, g) => (mean += g * n));
    this.element.dataset.seq = seq;
    this.element.dataset.mean = (mean / total).toFixed(2);
    // Below grey 8: the black reference's zero, blurred a little by the JPEG.
    this.element.dataset.darkFraction = (bins.slice(0, 8).reduce((a, b) => a + b, 0) / total).toFixed(4);
    this.element.dataset.rendered = 'true';
    // Bin counts on a square-root scale: the dark background would flatten the rest.
    this.chart.setData([levelsX, bins.map(Math.sqrt)]);
  }

  // Called with every frame: only a change is worth a redraw of 256 bars.
  setLevels(black, white) {
    if (black === this.black && white === this.white) return;
    this.black = black;
    this.white = white;
    this.chart.redraw(false, false);
  }

  drawLevels(u) {
    const ctx = u.ctx;
    ctx.save();
    ctx.lineWidth = 2;
    for (const [g, colour] of [[this.black, '#ff8a65'], [this.white, '#fff59d']]) {
      const x = u.valToPos(g, 'x', true);
      ctx.strokeStyle = colour;
      ctx.beginPath();
      ctx.moveTo(x, u.bbox.top);
      ctx.lineTo(x, u.bbox.top + u.bbox.height);
      ctx.stroke();
    }
    ctx.restore();
  }
}
