"""Planned ZMP against the simulated centre of pressure, as a plain SVG
(docs/figures/simulation_cop.svg; no plotting library needed)."""

import numpy as np

W, H, PAD = 760, 300, 50


def cop_svg(r, path):
    t, zmp, cop = r["t"], r["zmp"], r["cop"]
    x_lo, x_hi = t.min(), t.max()
    finite = np.isfinite(cop)
    y_lo = min(zmp.min(), cop[finite].min()) - 0.05
    y_hi = max(zmp.max(), cop[finite].max()) + 0.05
    sx = lambda v: PAD + (v - x_lo) / (x_hi - x_lo) * (W - 2 * PAD)
    sy = lambda v: H - PAD + (v - y_lo) / (y_hi - y_lo) * -(H - 2 * PAD)

    def line(xs, ys, colour, width):
        pts = " ".join(f"{sx(a):.1f},{sy(b):.1f}" for a, b in zip(xs, ys) if np.isfinite(b))
        return f'<polyline fill="none" stroke="{colour}" stroke-width="{width}" points="{pts}"/>'

    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
             f'<rect width="{W}" height="{H}" fill="white"/>',
             f'<line x1="{PAD}" y1="{H - PAD}" x2="{W - PAD}" y2="{H - PAD}" stroke="black"/>',
             f'<line x1="{PAD}" y1="{PAD}" x2="{PAD}" y2="{H - PAD}" stroke="black"/>']
    for s in range(int(np.ceil(x_lo)), int(x_hi) + 1):
        parts.append(f'<text x="{sx(s):.1f}" y="{H - PAD + 16}" text-anchor="middle">{s}</text>')
    for v in np.arange(np.ceil(y_lo), y_hi, 1.0):
        parts.append(f'<text x="{PAD - 6}" y="{sy(v) + 4:.1f}" text-anchor="end">{v:g}</text>')
    parts += [line(t, cop, "#d9541e", 1.2), line(t, zmp, "#1f5fa8", 1.6),
              f'<text x="{W / 2}" y="{H - 12}" text-anchor="middle">time [s]</text>',
              f'<text x="14" y="{H / 2}" transform="rotate(-90 14 {H / 2})" text-anchor="middle">x [m]</text>',
              f'<text x="{PAD + 10}" y="{PAD - 20}" fill="#1f5fa8">planned ZMP (gaitplan)</text>',
              f'<text x="{PAD + 190}" y="{PAD - 20}" fill="#d9541e">centre of pressure (MuJoCo)</text>',
              "</svg>"]
    with open(path, "w") as f:
        f.write("\n".join(parts) + "\n")
