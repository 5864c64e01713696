// What is drawn over a camera frame: each target's rotated box with its id
// and score, the outline of a higher-zoom field, and a scale bar in µm.

// A round scale-bar length (1, 2 or 5 times a power of ten µm) near a fifth
// of the view's width.
export function scaleBarUm(widthPx, umPerPx) {
  const target = (widthPx * umPerPx) / 5;
  const p = 10 ** Math.floor(Math.log10(target));
  for (const m of [5, 2, 1]) if (m * p <= target) return m * p;
  return p;
}

function polygon(ctx, corners) {
  ctx.beginPath();
  corners.forEach(([x, y], k) => (k ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
  ctx.closePath();
  ctx.stroke();
}

export function drawOverlay(ctx, view, meta, fields) {
  const s = ctx.canvas.width / 640;  // line widths and text follow the frame size
  ctx.save();
  ctx.lineWidth = 2 * s;
  ctx.font = `${14 * s}px system-ui, sans-serif`;
  for (const f of fields) {
    ctx.strokeStyle = '#ffd54f';
    ctx.setLineDash([6 * s, 4 * s]);
    polygon(ctx, f.corners_px);
    ctx.setLineDash([]);
    ctx.fillStyle = '#ffd54f';
    ctx.fillText(f.name, f.corners_px[0][0] + 4 * s, f.corners_px[0][1] + 16 * s);
  }
  for (const t of meta.targets || []) {
    ctx.strokeStyle = t.found === false ? '#ff5252' : '#69f0ae';
    polygon(ctx, t.corners_px);
    const [x, y] = t.corners_px.reduce(([a, b], [u, v]) => [Math.min(a, u), Math.min(b, v)], [1e9, 1e9]);
    const label = `${t.id}${t.part ? ' ' + t.part : ''} ${(t.score ?? 0).toFixed(2)}`;
    ctx.fillStyle = 'rgba(0,0,0,0.6)';
    ctx.fillRect(x, y - 18 * s, ctx.measureText(label).width + 6 * s, 18 * s);
    ctx.fillStyle = '#69f0ae';
    ctx.fillText(label, x + 3 * s, y - 4 * s);
  }
  const um = scaleBarUm(ctx.canvas.width, view.um_per_px);
  const px = um / view.um_per_px;
  const x0 = ctx.canvas.width - px - 16 * s, y0 = ctx.canvas.height - 16 * s;
  ctx.fillStyle = '#fff';
  ctx.fillRect(x0, y0, px, 4 * s);
  ctx.fillText(`${um} µm`, x0, y0 - 6 * s);
  ctx.restore();
}

// An assembly's paths over a frame: the jaws' tip planned (dashed) and as measured, plate µm turned into
// this view's pixels at the frame's stage position (world = plate + stage). The number of points drawn.
export function drawPaths(ctx, view, stageUm, paths) {
  if (!paths || !stageUm || !view.px_from_um) return 0;
  const [a, b] = view.px_from_um;
  const px = ([x, y]) => {
    const wx = x + stageUm[0], wy = y + stageUm[1];
    return [a[0] * wx + a[1] * wy + a[2], b[0] * wx + b[1] * wy + b[2]];
  };
  const s = ctx.canvas.width / 640;
  let drawn = 0;
  ctx.save();
  for (const [points, colour, dash] of [[paths.planned, '#4fc3f7', [8 * s, 5 * s]], [paths.executed, '#ff9800', []]]) {
    if (!points || points.length === 0) continue;
    ctx.strokeStyle = colour;
    ctx.fillStyle = colour;
    ctx.lineWidth = 2 * s;
    ctx.setLineDash(dash);
    ctx.beginPath();
    points.map(px).forEach(([x, y], k) => (k ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
    ctx.stroke();
    if (dash.length) for (const [x, y] of points.map(px)) ctx.fillRect(x - 2 * s, y - 2 * s, 4 * s, 4 * s);
    drawn += points.length;
  }
  ctx.restore();
  return drawn;
}
