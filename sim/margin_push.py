"""What margin buys in survived push (docs/simulation.md, *Margin against
push*): plans of paper-fig8 (rolling feet, ten steady steps) spanning the
steady margin, each walked under the stabilizer and pushed forward and
backward in the middle of single support of its middle step (bisection on
the impulse, sim/walk.py); a table as JSON and the figure as SVG.

usage: python sim/margin_push.py GAITPLAN_BINARY WORK_DIR OUT.json [OUT.svg]
"""

import json
import sys

import numpy as np

import walk

GAIT = {"foot_model": "rolling"}
# (op, hip or knots): the 10 mm grid's points of docs/simulation.md's table
# and the optimiser's optima; their margins are gaitplan's answers.
PLANS = [("evaluate", {"x_sd": 0.23, "x_ed": 0.35}), ("evaluate", {"x_sd": 0.20, "x_ed": 0.325}),
         ("evaluate", {"x_sd": 0.14, "x_ed": 0.325}), ("evaluate", {"x_sd": 0.10, "x_ed": 0.25}),
         ("evaluate", {"x_sd": 0.17, "x_ed": 0.30}), ("evaluate", {"x_sd": 0.17, "x_ed": 0.325}),
         ("evaluate", {"x_sd": 0.14, "x_ed": 0.30}), ("optimise", 0), ("optimise", 4)]
PHASE = "single_support_middle"


def request(op, what):
    base = {"preset": "paper-fig8", "gait": GAIT, "steps": 10}
    return {**base, "hip": what} if op == "evaluate" else {**base, "knots_per_phase": what}


def main(gaitplan, work, out, svg=None, iterations=6):
    rows = []
    for i, (op, what) in enumerate(PLANS):
        req = request(op, what)
        name = f"plan{i}"
        margin = walk.answer(gaitplan, work, req, op, name)["margin"]["min"]
        robot = walk.Robot(walk.export(gaitplan, work, req, op, name))
        walked = walk.Walk(robot).run().outcome()[0]
        pushes = walk.push_survival(robot, req, phases=[PHASE], iterations=iterations) if walked else {}
        rows.append({"op": op, "plan": what, "margin": margin, "walked": bool(walked),
                     "pushes": pushes})
        print(json.dumps(rows[-1]), file=sys.stderr)
    with open(out, "w") as f:
        json.dump(rows, f, indent=1)
    if svg:
        draw(rows, svg)
    return 0


def draw(rows, path, W=560, H=320, PAD=56):
    """Survived impulse (N s) against the steady margin (mm), forward and backward."""
    series = {"forward": "#1f5fa8", "backward": "#d9541e"}
    xs = [1000 * r["margin"] for r in rows]
    ys = [p["impulse"] for r in rows for p in r["pushes"].values()] + [0.0]
    x_lo, x_hi = min(xs) - 10, max(xs) + 10
    y_hi = max(ys) * 1.1 + 1
    sx = lambda v: PAD + (v - x_lo) / (x_hi - x_lo) * (W - 2 * PAD)
    sy = lambda v: H - PAD - v / y_hi * (H - 2 * PAD)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
             f'<rect width="{W}" height="{H}" fill="white"/>',
             f'<line x1="{PAD}" y1="{H - PAD}" x2="{W - PAD}" y2="{H - PAD}" stroke="black"/>',
             f'<line x1="{PAD}" y1="{PAD}" x2="{PAD}" y2="{H - PAD}" stroke="black"/>']
    for v in np.arange(np.ceil(x_lo / 25) * 25, x_hi, 25):
        parts.append(f'<text x="{sx(v):.1f}" y="{H - PAD + 16}" text-anchor="middle">{v:g}</text>')
    for v in np.arange(0, y_hi, 10):
        parts.append(f'<text x="{PAD - 6}" y="{sy(v) + 4:.1f}" text-anchor="end">{v:g}</text>')
    for j, (direction, colour) in enumerate(series.items()):
        pts = []
        for r in rows:
            p = r["pushes"].get(f"{direction},{PHASE}")
            impulse = p["impulse"] if p else 0.0  # a plan that does not walk survives no push
            x, y = sx(1000 * r["margin"]), sy(impulse)
            pts.append(f"{x:.1f},{y:.1f}")
            marker = "circle" if r["walked"] else "rect"
            parts.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="3.5" fill="{colour}"/>' if marker == "circle"
                         else f'<rect x="{x - 3.5:.1f}" y="{y - 3.5:.1f}" width="7" height="7" fill="none" stroke="{colour}"/>')
        parts.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1.4" points="{" ".join(pts)}"/>')
        parts.append(f'<text x="{PAD + 10 + 150 * j}" y="{PAD - 20}" fill="{colour}">push {direction}</text>')
    parts += [f'<text x="{W / 2}" y="{H - 14}" text-anchor="middle">steady margin [mm] (square: does not walk unpushed)</text>',
              f'<text x="14" y="{H / 2}" transform="rotate(-90 14 {H / 2})" text-anchor="middle">survived impulse [N s]</text>',
              "</svg>"]
    with open(path, "w") as f:
        f.write("\n".join(parts) + "\n")


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:5]))
