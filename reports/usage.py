"""``usage_profile.html``: the usage profile of one log as a self-contained page.

Input is the usage-profile dict of ``scenarios.analyze`` (schema
``roadclass.usage_profile/1``, documented there); nothing is computed here but the
drawing.  The page holds, as inline SVG written here directly (no plotting library: the
page is part of every ``roadclass analyze``, and importing matplotlib alone took longer
than analysing a half-hour log; no external files, no URLs, no scripts):

* the distance per road class (bar chart; beside the truth when the profile has one),
* the 2-D curve count, radius x angle, as a heat map (and the true one),
* the hilliness: counts per bin of H_p and |H_n| and the values per segment,
* a timeline of the road class and the mean speed per segment (over the distance
  when the profile carries no time stamps),

and tables: the estimators that ran and why others did not, the unclassified
distance by reason, the curves, the comparison with the truth, the log's problems.
Text is escaped by Jinja2's autoescape.
"""
from __future__ import annotations

import html
import io
import math
import re
from pathlib import Path

import jinja2

__all__ = ["usage_html", "write_usage_html", "unique_ids", "svg_inline", "CLASS_COLOURS", "UNCLASSIFIED_COLOUR"]

#: Colours of the road classes A ... H (good to very poor) and of "unclassified".
CLASS_COLOURS = ("#1a9850", "#66bd63", "#a6d96a", "#fee08b", "#fdae61", "#f46d43", "#d73027", "#a50026")
UNCLASSIFIED_COLOUR = "#bdbdbd"
_EST, _TRUE = "#3572b0", "#999999"


_ID = re.compile(r'\bid="([^"]+)"')


def unique_ids(svg: str, prefix: str) -> str:
    """Prefix every id of an inline SVG and every reference to it (``href="#id"``,
    ``url(#id)``): matplotlib names clip paths, markers and glyphs from a fixed hash salt,
    so several SVGs inlined into one page would share ids and borrow each other's clip
    paths."""
    ids = set(_ID.findall(svg))
    if not ids:
        return svg
    names = "|".join(re.escape(i) for i in sorted(ids, key=len, reverse=True))
    svg = re.sub(rf'\bid="({names})"', lambda m: f'id="{prefix}-{m[1]}"', svg)
    svg = re.sub(rf'href="#({names})"', lambda m: f'href="#{prefix}-{m[1]}"', svg)
    return re.sub(rf"url\(#({names})\)", lambda m: f"url(#{prefix}-{m[1]})", svg)


def svg_inline(fig, name: str) -> str:
    """A matplotlib figure as inline SVG with ids unique to ``name`` (one name per figure
    of the page; the fleet report's figures)."""
    import matplotlib.pyplot as plt

    buf = io.StringIO()
    with plt.rc_context({"svg.hashsalt": "roadclass", "svg.fonttype": "path"}):
        fig.savefig(buf, format="svg", bbox_inches="tight",
                    metadata={"Date": None, "Creator": None, "Format": None, "Type": None})
    plt.close(fig)
    s = buf.getvalue()
    return unique_ids(s[s.index("<svg"):], name)


def _classes(profile: dict) -> list[str]:
    return [c for c in profile["road_class_distance_m"] if c != "unclassified"]


def _colour(c, classes) -> str:
    if c is None or c not in classes:
        return UNCLASSIFIED_COLOUR
    return CLASS_COLOURS[classes.index(c) % len(CLASS_COLOURS)]


def _edge_labels(edges, fmt="{:g}") -> list[str]:
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        out.append(f"{fmt.format(a)}-{fmt.format(b) if b is not None else '∞'}" if a is not None else "?")
    return out


# --------------------------------------------------------------------- SVG drawing
# The page's figures are drawn here as plain SVG (no plotting library: importing
# matplotlib took longer than analysing a half-hour log).  Coordinates are pixels of the
# SVG's viewBox; text inherits the page's sans-serif font.
_INK, _GRID, _FS, _TICK = "#222", "#dddddd", 14, 13
#: Matplotlib's "Blues" colour map at nine stops (the heat maps' colours).
_BLUES = ("#f7fbff", "#deebf7", "#c6dbef", "#9ecae1", "#6baed6", "#4292c6", "#2171b5", "#08519c", "#08306b")


def _f(x: float) -> str:
    """A pixel coordinate, one decimal."""
    s = f"{x:.1f}"
    return s[:-2] if s.endswith(".0") else s


def _esc(s) -> str:
    return html.escape(str(s), quote=True)


def _text(x, y, s, size=_FS, anchor="middle", rotate=None, fill=_INK, weight=None, baseline="central") -> str:
    rot = f' transform="rotate({rotate} {_f(x)} {_f(y)})"' if rotate else ""
    w = f' font-weight="{weight}"' if weight else ""
    return (f'<text x="{_f(x)}" y="{_f(y)}" font-size="{size}" text-anchor="{anchor}" dominant-baseline="{baseline}" '
            f'fill="{fill}"{w}{rot}>{_esc(s)}</text>')


def _nice_ticks(lo: float, hi: float, n: int = 6) -> list[float]:
    """Round tick values (steps 1, 2, 2.5, 5 x 10^k) covering lo ... hi."""
    if not hi > lo:
        hi = lo + 1.0
    raw = (hi - lo) / n
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw * (1 - 1e-9))
    k0, k1 = math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9)
    return [round(k * step, 10) for k in range(k0, k1 + 1)]


def _blues(frac: float) -> str:
    """Colour of the Blues map at 0 <= frac <= 1 (linear between its stops)."""
    frac = min(max(frac, 0.0), 1.0) * (len(_BLUES) - 1)
    i = min(int(frac), len(_BLUES) - 2)
    u = frac - i
    a, b = (tuple(int(c[k:k + 2], 16) for k in (1, 3, 5)) for c in (_BLUES[i], _BLUES[i + 1]))
    return "#" + "".join(f"{round(x + u * (y - x)):02x}" for x, y in zip(a, b))


class _Panel:
    """One plot area of a figure: data coordinates (``xlim``, ``ylim``) mapped onto the
    pixel box (x, y, w, h); the drawing calls append SVG elements to ``parts``."""

    def __init__(self, x, y, w, h, xlim, ylim):
        self.x, self.y, self.w, self.h = x, y, w, h
        self.xlim, self.ylim = (float(xlim[0]), float(xlim[1])), (float(ylim[0]), float(ylim[1]))
        self.parts: list[str] = []

    def px(self, v: float) -> float:
        a, b = self.xlim
        return self.x + (v - a) / (b - a) * self.w

    def py(self, v: float) -> float:
        a, b = self.ylim
        return self.y + self.h - (v - a) / (b - a) * self.h

    def rect(self, x0, x1, y0, y1, fill, stroke=None, sw=1.0, crisp=False) -> None:
        a, b = sorted((self.px(x0), self.px(x1)))
        c, d = sorted((self.py(y0), self.py(y1)))
        st = f' stroke="{stroke}" stroke-width="{sw:g}"' if stroke else ""
        st += ' shape-rendering="crispEdges"' if crisp else ""  # no seams between neighbours
        self.parts.append(f'<rect x="{_f(a)}" y="{_f(c)}" width="{_f(b - a)}" height="{_f(d - c)}" '
                          f'fill="{fill}"{st}/>')

    def line(self, xs, ys, stroke=_INK, sw=1.0) -> None:
        pts = " ".join(f"{_f(self.px(a))},{_f(self.py(b))}" for a, b in zip(xs, ys))
        self.parts.append(f'<polyline points="{pts}" fill="none" stroke="{stroke}" stroke-width="{sw:g}" '
                          'stroke-linejoin="round"/>')

    def hline(self, v, stroke=_INK, sw=0.6) -> None:
        y = _f(self.py(v))
        self.parts.append(f'<line x1="{_f(self.x)}" y1="{y}" x2="{_f(self.x + self.w)}" y2="{y}" stroke="{stroke}" '
                          f'stroke-width="{sw:g}"/>')

    def title(self, s: str) -> None:
        self.parts.append(_text(self.x + self.w / 2, self.y - 16, s, size=15))

    def frame(self) -> None:
        self.parts.append(f'<rect x="{_f(self.x)}" y="{_f(self.y)}" width="{_f(self.w)}" height="{_f(self.h)}" '
                          f'fill="none" stroke="{_INK}" stroke-width="0.8"/>')

    def yaxis(self, label: str, ticks=None, labels=None, grid=False) -> None:
        ticks = _nice_ticks(*self.ylim) if ticks is None else ticks
        labels = [f"{t:g}" for t in ticks] if labels is None else labels
        for t, s in zip(ticks, labels):
            y = self.py(t)
            if grid:
                self.parts.append(f'<line x1="{_f(self.x)}" y1="{_f(y)}" x2="{_f(self.x + self.w)}" y2="{_f(y)}" '
                                  f'stroke="{_GRID}" stroke-width="0.8"/>')
            self.parts.append(f'<line x1="{_f(self.x - 4)}" y1="{_f(y)}" x2="{_f(self.x)}" y2="{_f(y)}" '
                              f'stroke="{_INK}" stroke-width="0.8"/>')
            self.parts.append(_text(self.x - 7, y, s, size=_TICK, anchor="end"))
        width = max((len(s) for s in labels), default=1)
        self.parts.append(_text(self.x - 18 - 7.5 * width, self.y + self.h / 2, label, rotate=-90))

    def xaxis(self, label: str, ticks=None, labels=None, rotate=0) -> None:
        ticks = _nice_ticks(*self.xlim, n=8) if ticks is None else ticks
        labels = [f"{t:g}" for t in ticks] if labels is None else labels
        y = self.y + self.h
        for t, s in zip(ticks, labels):
            x = self.px(t)
            self.parts.append(f'<line x1="{_f(x)}" y1="{_f(y)}" x2="{_f(x)}" y2="{_f(y + 4)}" stroke="{_INK}" '
                              'stroke-width="0.8"/>')
            if rotate:
                self.parts.append(_text(x + 3, y + 9, s, size=_TICK, anchor="end", rotate=-rotate, baseline="hanging"))
            else:
                self.parts.append(_text(x, y + 8, s, size=_TICK, baseline="hanging"))
        drop = 32 + (0.5 * 7.5 * max((len(s) for s in labels), default=0) if rotate else 0)
        self.parts.append(_text(self.x + self.w / 2, y + drop, label, baseline="hanging"))

    def legend(self, items, x=None, y=None, row=False) -> None:
        """Swatches and labels from (x, y) (pixels; default: inside the top right corner),
        one under the other or, with ``row``, side by side; ``items``: (label, fill,
        stroke) with fill a colour or ``url(#pattern)``, or (label, "line", colour) for a
        line sample."""
        widths = [len(s) * 7.5 + 34 for s, *_ in items]
        if x is None:
            x = self.x + self.w - (sum(widths) if row else max(widths)) - 4
        y = self.y + 8 if y is None else y
        for k, (label, fill, stroke) in enumerate(items):
            cx, cy = (x + sum(widths[:k]), y) if row else (x, y + k * 20)
            if fill == "line":
                self.parts.append(f'<line x1="{_f(cx)}" y1="{_f(cy + 6)}" x2="{_f(cx + 18)}" y2="{_f(cy + 6)}" '
                                  f'stroke="{stroke}" stroke-width="2"/>')
            else:
                st = f' stroke="{stroke}" stroke-width="0.8"' if stroke else ""
                self.parts.append(f'<rect x="{_f(cx)}" y="{_f(cy)}" width="18" height="12" fill="{fill}"{st}/>')
            self.parts.append(_text(cx + 24, cy + 6, label, size=_TICK, anchor="start"))


def _svg(name: str, width: float, height: float, panels, title: str, defs: str = "") -> str:
    """The figure as inline SVG (``name`` prefixes its ids: one per figure of the page)."""
    body = "".join("".join(p.parts) for p in panels)
    d = f"<defs>{defs}</defs>" if defs else ""
    return (f'<svg viewBox="0 0 {_f(width)} {_f(height)}" width="{_f(width)}" height="{_f(height)}" role="img" '
            f'aria-labelledby="{name}-title" font-family="sans-serif">'
            f'<title id="{name}-title">{_esc(title)}</title>{d}'
            f'<rect width="100%" height="100%" fill="white"/>{body}</svg>')


def _hatch(pid: str, colour: str) -> str:
    return (f'<pattern id="{pid}" patternUnits="userSpaceOnUse" width="6" height="6" patternTransform="rotate(45)">'
            f'<rect width="6" height="6" fill="white"/><line x1="0" y1="0" x2="0" y2="6" stroke="{colour}" '
            'stroke-width="1.2"/></pattern>')


# ------------------------------------------------------------------------- figures
def _fig_class_distance(profile: dict) -> str:
    classes = _classes(profile)
    keys = classes + ["unclassified"]
    est = [profile["road_class_distance_m"][k] / 1000 for k in keys]
    truth = profile.get("truth", {}).get("road_class_distance_m")
    tru = [truth[k]["true"] / 1000 for k in keys] if truth else []
    top = max(est + tru + [1e-9]) * 1.08
    ticks = _nice_ticks(0.0, top)
    p = _Panel(80, 40, 640, 240, (-0.5, len(keys) - 0.5), (0.0, max(top, ticks[-1])))
    p.yaxis("distance [km]", ticks, grid=True)
    name = "class-distance"
    if truth:
        w = 0.4
        for i, k in enumerate(keys):
            p.rect(i - w, i, 0, est[i], _colour(k, classes), "black", 0.8)
            p.rect(i, i + w, 0, tru[i], f"url(#{name}-hatch)", _TRUE, 0.8)
        p.legend([("estimated", CLASS_COLOURS[0], "black"), ("true", f"url(#{name}-hatch)", _TRUE)])
    else:
        for i, k in enumerate(keys):
            p.rect(i - 0.35, i + 0.35, 0, est[i], _colour(k, classes), "black", 0.8)
    p.xaxis("", list(range(len(keys))), keys)
    p.frame()
    p.title("Distance per road class (ISO 8608)")
    return _svg(name, 740, 330, [p], "Distance per road class (ISO 8608)", _hatch(f"{name}-hatch", _TRUE))


def _heat(p: _Panel, counts, rlab, alab, title) -> None:
    c = [[float(v) for v in row] for row in counts]
    top = max([1.0] + [v for row in c for v in row])
    for i, row in enumerate(c):
        for j, v in enumerate(row):
            p.rect(j - 0.5, j + 0.5, i - 0.5, i + 0.5, _blues(v / top))
            if v:
                p.parts.append(_text(p.px(j), p.py(i), f"{int(v)}", size=_TICK,
                                     fill="white" if v > 0.6 * top else "black"))
    p.xaxis("mean curve angle [deg]", list(range(len(alab))), alab, rotate=30)
    p.yaxis("mean curve radius [m]", list(range(len(rlab))), rlab)
    p.frame()
    p.title(title)


def _fig_curve_counts(profile: dict) -> str | None:
    cc = profile.get("curve_counts")
    if not cc:
        return None
    rlab = _edge_labels(cc["radius_edges_m"])
    alab = _edge_labels(cc["angle_edges_deg"], "{:.0f}")
    tc = profile.get("truth", {}).get("curves")
    nr, na = len(rlab), len(alab)
    lim = ((-0.5, na - 0.5), (-0.5, nr - 0.5))
    if tc:
        panels = [_Panel(115, 40, 340, 260, *lim), _Panel(620, 40, 340, 260, *lim)]
        _heat(panels[0], cc["counts"], rlab, alab, "Curve count, estimated")
        _heat(panels[1], tc["counts_true"], rlab, alab, "Curve count, true (minimum radius)")
        width = 980
    else:
        panels = [_Panel(115, 40, 380, 260, *lim)]
        _heat(panels[0], cc["counts"], rlab, alab, "Curve count (radius x angle)")
        width = 515
    return _svg("curve-counts", width, 410, panels, "Curve count: mean radius x mean angle")


def _fig_hilliness(profile: dict) -> str | None:
    hp = profile.get("hilliness_per_km")
    if not hp:
        return None
    lab = _edge_labels(hp["bin_edges_m"])
    up, down = "#d95f02", "#1b9e77"
    cp, cn = hp["counts_positive"], hp["counts_negative"]
    top = max(cp + cn + [1]) * 1.08
    ticks = _nice_ticks(0.0, top)
    a = _Panel(80, 40, 360, 230, (-0.5, len(lab) - 0.5), (0.0, max(top, ticks[-1])))
    a.yaxis("complete segments", ticks, grid=True)
    for i, (u, d) in enumerate(zip(cp, cn)):
        a.rect(i - 0.4, i, 0, u, up)
        a.rect(i, i + 0.4, 0, d, down)
    a.xaxis(f"elevation gain per {hp['segment_length_m']:g} m segment [m]", list(range(len(lab))), lab, rotate=30)
    a.legend([("H_p (up)", up, None), ("|H_n| (down)", down, None)])
    a.frame()
    a.title("Hilliness bins")
    segs = hp["segments"]
    tr = profile.get("truth", {}).get("hilliness_per_km")
    ts = tr["segments"] if tr and tr["segments"] else []
    vals = [s["h_p_m"] for s in segs] + [s["h_n_m"] for s in segs]
    vals += [s["h_p_true_m"] for s in ts] + [s["h_n_true_m"] for s in ts]
    lo, hi = min(vals + [0.0]), max(vals + [1.0])
    pad = 0.06 * (hi - lo)
    idx = [s["index"] for s in segs] + [s["index"] for s in ts]
    xl = (min(idx + [0]) - 1.0, max(idx + [0]) + 1.0)
    b = _Panel(595, 40, 370, 230, xl, (lo - pad, hi + pad))
    b.yaxis("elevation gain [m]", [t for t in _nice_ticks(lo - pad, hi + pad)])
    for s in segs:
        i = float(s["index"])
        b.rect(i - 0.5, i + 0.5, 0, s["h_p_m"], up)
        b.rect(i - 0.5, i + 0.5, 0, s["h_n_m"], down)
    for s in ts:
        for key in ("h_p_true_m", "h_n_true_m"):
            x, y = b.px(s["index"]), b.py(s[key])
            b.parts.append(f'<line x1="{_f(x - 4)}" y1="{_f(y)}" x2="{_f(x + 4)}" y2="{_f(y)}" stroke="black" '
                           'stroke-width="1.5"/>')
    b.hline(0.0, "black", 0.6)
    b.xaxis("segment", [t for t in _nice_ticks(*xl) if xl[0] < t < xl[1]])
    if segs:
        items = [("H_p", up, None), ("H_n", down, None)] + ([("true", "line", "black")] if ts else [])
        b.legend(items)
    b.frame()
    b.title("Hilliness per segment")
    return _svg("hilliness", 985, 370, [a, b], "Hilliness: bins and values per segment")


def _fig_timeline(profile: dict) -> str | None:
    segs = profile.get("segments") or []
    if not segs:
        return None
    classes = _classes(profile)
    timed = all("t_start_s" in s for s in segs)
    true_segs = (profile.get("truth") or {}).get("segments") or []

    def spans_of(rows):
        if timed:
            return [r["t_start_s"] / 60 for r in rows], [r["t_end_s"] / 60 for r in rows]
        starts, acc = [], 0.0
        for r in rows:
            starts.append(acc / 1000)
            acc += r["distance_m"]
        return starts, starts[1:] + [acc / 1000]

    x0, x1 = spans_of(segs)
    xlabel = "time [min]" if timed else "distance [km] (no time stamps)"
    top = max(max(s["mean_speed_mps"] for s in segs) * 3.6, 1.0)
    bands = [(segs, x0, x1, (-0.14 * top, -0.02 * top), "estimated")]
    if true_segs and (timed or all("distance_m" in r for r in true_segs)):
        t0, t1 = spans_of(true_segs)
        bands = [(segs, x0, x1, (-0.10 * top, -0.02 * top), "estimated"),
                 (true_segs, t0, t1, (-0.20 * top, -0.12 * top), "true")]
    low = min(b[3][0] for b in bands)
    xl = (x0[0], x1[-1] if x1[-1] > x0[0] else x0[0] + 1.0)
    p = _Panel(80, 40, 800, 230, xl, (low - 0.01 * top, top * 1.05))
    p.yaxis("mean speed [km/h]", [t for t in _nice_ticks(0.0, top * 1.05) if t <= top * 1.05])
    for rows, a0, a1, (ylo, yhi), label in bands:
        run = None  # adjacent segments of one colour are drawn as one rectangle
        for a, b, s in zip(a0, a1, rows):
            c = _colour(s["road_class"], classes)
            if run and run[2] == c and abs(run[1] - a) < 1e-12:
                run[1] = b
                continue
            if run:
                p.rect(run[0], run[1], ylo, yhi, run[2], crisp=True)
            run = [a, b, c]
        if run:
            p.rect(run[0], run[1], ylo, yhi, run[2], crisp=True)
        p.parts.append(_text(p.x + p.w + 4, p.py((ylo + yhi) / 2), label, size=12, anchor="start"))
    xs, ys = [], []
    for a, b, s in zip(x0, x1, segs):
        v = s["mean_speed_mps"] * 3.6
        xs += [a, b]
        ys += [v, v]
    p.line(xs, ys, "black", 1.2)
    p.hline(0.0, "black", 0.6)
    p.xaxis(xlabel, [t for t in _nice_ticks(*xl, n=10) if xl[0] <= t <= xl[1]])
    p.frame()
    p.title("Timeline: road class (band) and mean speed per segment")
    items = [(c, _colour(c, classes), None) for c in classes] + [("unclassified", UNCLASSIFIED_COLOUR, None)]
    p.legend(items, x=p.x, y=p.y + p.h + 58, row=True)
    return _svg("timeline", 960, 350, [p], "Timeline: road class and mean speed per segment")


# ------------------------------------------------------------------------ template
_TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>Usage profile{% if name %} – {{ name }}{% endif %}</title>
<style>
body { font-family: sans-serif; max-width: 1100px; margin: 1em auto; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.2em 0; font-size: 90%; }
th, td { border: 1px solid #ccc; padding: 2px 8px; text-align: right; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; }
.no { color: #a50026; } .yes { color: #1a9850; } .small { font-size: 85%; color: #555; }
figure { margin: 0.5em 0 1.5em 0; } svg { max-width: 100%; height: auto; }
</style></head><body>
<h1>Usage profile{% if name %} – {{ name }}{% endif %}</h1>
<p class="small">schema {{ p.schema }}; {{ '%.3f' % (p.distance_m / 1000) }} km in {{ '%.0f' % p.duration_s }} s
({{ p.source.n_samples }} samples at {{ p.source.fs_hz }} Hz{% if p.source.get('path') %}, {{ p.source.path }}{% endif %});
{% if not p.privacy.timestamps %}<b>no time stamps</b> (privacy, the paper Sec. 7){% else %}with time stamps{% endif %}.</p>

<h2>Estimators</h2>
<table><tr><th class="l">estimator</th><th class="l">ran</th><th class="l">why</th></tr>
{% for name, e in p.estimators.items() %}<tr><td class="l">{{ name }}</td>
<td class="l {{ 'yes' if e.ran else 'no' }}">{{ 'yes' if e.ran else 'no' }}</td><td class="l">{{ e.reason }}</td></tr>
{% endfor %}</table>

<h2>Road classes</h2>
<figure>{{ fig_classes | safe }}</figure>
<table><tr><th class="l">class</th><th>distance [m]</th><th>share</th>{% if t %}<th>true [m]</th><th>est. − true [m]</th>{% endif %}</tr>
{% for c, d in p.road_class_distance_m.items() %}<tr><td class="l">{{ c }}</td><td>{{ '%.1f' % d }}</td>
<td>{{ '%.1f %%' % (100 * d / p.distance_m) if p.distance_m > 0 else '–' }}</td>
{% if t %}<td>{{ '%.1f' % t.road_class_distance_m[c].true }}</td><td>{{ '%+.1f' % t.road_class_distance_m[c].diff }}</td>{% endif %}</tr>
{% endfor %}<tr><th class="l">total</th><th>{{ '%.1f' % p.distance_m }}</th><th></th>{% if t %}<th>{{ '%.1f' % t.distance_m.true }}</th><th>{{ '%+.1f' % (p.distance_m - t.distance_m.true) }}</th>{% endif %}</tr></table>
{% if p.bridged_distance_m > 0 %}<p>{{ '%.1f' % p.bridged_distance_m }} m of the distance were bridged over missing speed samples.</p>{% endif %}
{% if p.unclassified_by_reason_m %}<table><tr><th class="l">unclassified because</th><th>distance [m]</th></tr>
{% for r, d in p.unclassified_by_reason_m.items() %}<tr><td class="l">{{ r }}</td><td>{{ '%.1f' % d }}</td></tr>{% endfor %}</table>{% endif %}
{% set bounds = p.get('unclassified_at_least_m') or {} %}{% if bounds.values()|sum > 0 %}<table><tr><th class="l">of the unclassified, with a lower bound</th><th>distance [m]</th></tr>
{% for c, d in bounds.items() if d > 0 %}<tr><td class="l">at least {{ c }}</td><td>{{ '%.1f' % d }}</td></tr>{% endfor %}</table>
<p>A buffer that a validity check rejected (lift-off, travel limit, clipping, impulsive) keeps its estimate from the spring deflections as a lower bound of its class: the road is at least that rough.</p>{% endif %}
{% if t and t.buffers %}<p>Buffers classified: {{ t.buffers.classified }} of {{ t.buffers.n }};
accuracy {{ '%.1f' % (100 * t.buffers.accuracy) if t.buffers.accuracy is not none else '–' }} %
(95 % interval {{ '%.1f' % (100 * t.buffers.accuracy_ci95[0]) if t.buffers.accuracy_ci95[0] is not none else '–' }} –
{{ '%.1f' % (100 * t.buffers.accuracy_ci95[1]) if t.buffers.accuracy_ci95[1] is not none else '–' }} %),
largest class error {{ t.buffers.max_class_error }}.</p>
<table><tr><th class="l">true \\ predicted</th>{% for c in t.buffers.labels %}<th>{{ c }}</th>{% endfor %}</tr>
{% for row in t.buffers.confusion %}<tr><th class="l">{{ t.buffers.labels[loop.index0] }}</th>{% for v in row %}<td>{{ v if v else '' }}</td>{% endfor %}</tr>{% endfor %}
</table><p class="small">Confusion matrix: {{ t.buffers.confusion_axes }}.</p>{% endif %}

<h2>Timeline</h2>
{% if fig_timeline %}<figure>{{ fig_timeline | safe }}</figure>{% endif %}
<p class="small">{{ p.segments | length }} segments (runs of buffers with the same class or reason).</p>

<h2>Curves</h2>
{% if p.curves is none %}<p>Not estimated: {{ p.estimators.curves.reason }}.</p>{% else %}
<p>{{ p.curves | length }} curves; road curviness {{ '%.2f' % p.curviness_per_km.mean_rad_per_km if p.curviness_per_km.mean_rad_per_km is not none else '–' }} rad/km;
{{ p.curve_counts.n_small }} candidates turning by 60° or less were not counted.</p>
{% if fig_curves %}<figure>{{ fig_curves | safe }}</figure>{% endif %}
{% if t and t.curves %}<p>vs truth: detected {{ t.curves.detected }} of {{ t.curves.n_true }}, missed {{ t.curves.missed }},
false {{ t.curves.false }}; largest |error| of radius (vs minimum radius) {{ pct(t.curves.max_abs_radius_err) }},
angle {{ pct(t.curves.max_abs_angle_err) }}, curviness {{ pct(t.curves.max_abs_curviness_err) }}.</p>
<table><tr><th class="l">curve</th><th class="l">dir.</th><th>R min [m]</th><th>r̄ [m]</th><th>err</th><th>γ true [°]</th><th>γ̄ [°]</th><th>err</th><th>c true [rad]</th><th>c [rad]</th><th>err</th></tr>
{% for r in t.curves.curves %}<tr><td class="l">{{ r.label }}</td><td class="l">{{ r.direction }}</td><td>{{ '%.0f' % r.min_radius_m }}</td>
{% if r.estimate %}<td>{{ '%.1f' % r.estimate.mean_radius_m }}</td><td>{{ pct(r.radius_err) }}</td><td>{{ '%.0f' % r.angle_true_deg }}</td><td>{{ '%.1f' % r.estimate.mean_angle_deg }}</td><td>{{ pct(r.angle_err) }}</td><td>{{ '%.3f' % r.curviness_true_rad }}</td><td>{{ '%.3f' % r.estimate.curviness_rad }}</td><td>{{ pct(r.curviness_err) }}</td>
{% else %}<td colspan="8" class="l no">missed</td>{% endif %}</tr>{% endfor %}</table>
{% else %}<table><tr><th>No</th>{% if p.privacy.timestamps %}<th>start [s]</th>{% endif %}<th class="l">dir.</th><th>r̄ [m]</th><th>γ̄ [°]</th><th>c [rad]</th><th>v̄ [km/h]</th></tr>
{% for c in p.curves[:500] %}<tr><td>{{ loop.index }}</td>{% if p.privacy.timestamps %}<td>{{ '%.1f' % c.t_start_s }}</td>{% endif %}<td class="l">{{ c.direction }}</td>
<td>{{ '%.1f' % c.mean_radius_m }}</td><td>{{ '%.1f' % c.mean_angle_deg }}</td><td>{{ '%.3f' % c.curviness_rad }}</td><td>{{ '%.1f' % (3.6 * c.mean_speed_mps) }}</td></tr>{% endfor %}
</table>{% if p.curves | length > 500 %}<p class="small">first 500 of {{ p.curves | length }} shown; all are in usage_profile.json.</p>{% endif %}{% endif %}
{% endif %}

<h2>Hilliness</h2>
{% if p.elevation_gain_m is none %}<p>Not estimated: {{ p.estimators.hilliness.reason }}.</p>{% else %}
<p>Elevation gain +{{ '%.1f' % p.elevation_gain_m.positive }} m / {{ '%.1f' % p.elevation_gain_m.negative }} m
({{ p.elevation_gain_m.source }}; measured over {{ '%.1f' % (p.elevation_gain_m.measured_distance_m / 1000) }} km).
{% if t and t.elevation_gain_m %}True +{{ '%.1f' % t.elevation_gain_m.positive.true }} m / {{ '%.1f' % t.elevation_gain_m.negative.true }} m
(errors {{ pct(t.elevation_gain_m.positive.rel_err) }} / {{ pct(t.elevation_gain_m.negative.rel_err) }}).{% endif %}</p>
{% if fig_hills %}<figure>{{ fig_hills | safe }}</figure>{% endif %}{% endif %}

{% if p.source.problems or p.notes %}<h2>What the log reader and the analysis noticed</h2><ul>
{% for q in p.source.problems %}<li>{{ q.kind }}{% if q.channel %} ({{ q.channel }}){% endif %}: {{ q.get('message') or q.count }}</li>{% endfor %}
{% for n in p.notes %}<li>{{ n }}</li>{% endfor %}</ul>{% endif %}
</body></html>
"""


def _pct(x) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{100 * x:+.1f} %"


def usage_html(profile: dict, title: str = "") -> str:
    """The page for a usage-profile dict (``scenarios.analyze``) as a string."""
    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined)
    env.globals["pct"] = _pct
    tpl = env.from_string(_TEMPLATE)
    return tpl.render(
        p=profile, t=profile.get("truth"), name=title or (profile.get("truth") or {}).get("ride") or "",
        fig_classes=_fig_class_distance(profile), fig_curves=_fig_curve_counts(profile),
        fig_hills=_fig_hilliness(profile), fig_timeline=_fig_timeline(profile))


def write_usage_html(profile: dict, path: str | Path, title: str = "") -> Path:
    """Write :func:`usage_html` to ``path`` (via a temporary file, then renamed)."""
    p = Path(path)
    tmp = p.with_suffix(p.suffix + ".tmp")
    tmp.write_text(usage_html(profile, title), encoding="utf-8")
    tmp.replace(p)
    return p
