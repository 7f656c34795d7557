"""The paper's panels (a)-(f), the phase portraits, and the rules every
figure follows: every line drawn from every sample (its ``gid``
``"<controller>:<signal>"``), legends and notes outside the axes.
"""

import textwrap

import numpy as np

from .report import configuration
from .simulation import scenario
from .segments import segment_mask
from .study import LABEL

__all__ = ["FIGURES", "draw_figures", "save_figures", "clip_limit",
           "legend_outside", "legend_overlaps", "subtitle", "STYLE"]

#: Line style of each of the paper's loops: lines that coincide stay
#: apart, FLC-SLDO on top.
STYLE = {"flc": {"color": "C0", "lw": 5.0, "ls": "-", "zorder": 2},
         "flc-i": {"color": "C1", "lw": 1.4, "ls": "-", "zorder": 3},
         "flc-bndo": {"color": "C2", "lw": 3.4, "ls": (0, (3, 1.5)),
                      "zorder": 4},
         "flc-sldo": {"color": "C3", "lw": 1.8, "ls": "-", "zorder": 5}}

#: Colours of the designs of a study's figure, in order (tab10 without the
#: red of the headline design).
_PALETTE = ("C0", "C1", "C2", "C4", "C5", "C6", "C8", "C9", "k", "C7")


def design_style(i, headline=False):
    """The line style of a study's i-th design; the ``headline`` design
    red, wider and on top."""
    if headline:
        return {"color": "C3", "lw": 2.6, "zorder": 5, "marker": "o",
                "ms": 4}
    return {"color": _PALETTE[i % len(_PALETTE)], "lw": 1.3, "zorder": 3,
            "marker": "os^vD<>ph*"[i % 10], "ms": 3.5,
            "ls": ("-", "--", "-.", ":")[i // len(_PALETTE) % 4]}


#: The estimation signals' names with their equations, for legends.
_NAMES = {"tau_c": "tau_c, eq (17)", "tau_n": "tau_n, eq (24)"}
_SIGNAL_COLOR = {"tau_c": "C0", "tau_n": "C1"}


def small_multiples(n, ncols, size, **kw):
    """A grid of ``n`` panels, ``ncols`` a row, each ``size`` inches, x
    shared: the figure and its panels in reading order."""
    import matplotlib.pyplot as plt
    nrows = -(-n // ncols)
    fig, grid = plt.subplots(nrows, ncols, squeeze=False, sharex=True,
                             figsize=(size[0] * ncols,
                                      size[1] * nrows + 1.4), **kw)
    flat = list(grid.ravel())
    for ax in flat[n:]:
        ax.set_visible(False)
    for col in range(ncols):
        if flat[col:n:ncols]:
            flat[col:n:ncols][-1].xaxis.set_tick_params(labelbottom=True)
    return fig, flat[:n]


def legend_outside(ax, **kw):
    """A legend right of the axes, outside them: it covers no data."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0),
                     borderaxespad=0.0, fontsize=kw.pop("fontsize", 8), **kw)


def note_outside(ax, text, width=30):
    """A note right of the axes at their bottom, wrapped to ``width``."""
    return ax.annotate("\n".join(textwrap.wrap(text, width)), (1.01, 0.0),
                       xycoords="axes fraction", ha="left", va="bottom",
                       fontsize=8)


def legend_overlaps(fig):
    """The plotted points inside the axes that a legend's or a note's box
    covers: (axes' label or index, the artist's label, how many)."""
    fig.canvas.draw()
    out = []
    for i, ax in enumerate(fig.axes):
        boxes = [lg.get_window_extent() for lg in
                 [ax.get_legend()] + list(fig.legends) + ax.texts
                 if lg is not None and lg.get_visible()]
        if not boxes:
            continue
        frame = ax.get_window_extent()
        name = ax.get_label() or str(i)

        def count(points):
            points = points[np.all(np.isfinite(points), axis=1)]
            shown = points[_inside(frame, points)]
            return sum(int(np.sum(_inside(b, shown))) for b in boxes)

        clouds = [(ln.get_label(), ax.transData,
                   np.asarray(ln.get_xydata(), dtype=float))
                  for ln in ax.get_lines() if ln.get_visible()] + [
            (c.get_label(), c.get_offset_transform(), c.get_offsets())
            for c in ax.collections]
        for label, to_display, xy in clouds:
            n = count(to_display.transform(xy)) if len(xy) else 0
            if n:
                out.append((name, label, n))
        for patch in ax.patches:
            ext = patch.get_window_extent()
            visible = ext.intersection(ext, frame)
            if visible is not None and visible.width > 0 and \
                    visible.height > 0 and any(
                        visible.overlaps(b) for b in boxes):
                out.append((name, patch.get_label(), 1))
    return out


def _inside(box, points):
    """Which display points (n x 2) lie in a box."""
    x, y = points[:, 0], points[:, 1]
    return (x >= box.x0) & (x <= box.x1) & (y >= box.y0) & (y <= box.y1)


def subtitle(study, kinds, width=110):
    """The configuration line of a figure, wrapped (`configuration`)."""
    return "\n".join(textwrap.wrap(configuration(study, kinds), width))


#: Figures: file name -> caption (the paper's panels).
FIGURES = {
    "fig_a_x1.png": "(a) The responses of state x1",
    "fig_b_x2.png": "(b) The responses of state x2",
    "fig_c_control.png": "(c) The control signals",
    "fig_d_disturbance.png": "(d) The true and estimated values of the "
                             "disturbance",
    "fig_e_estimation.png": "(e) The estimation signals",
    "fig_f_q.png": "(f) The parameter q",
    "fig_phase_a.png": "Phase portrait (a), first segment",
    "fig_phase_b.png": "Phase portrait (b), second segment",
    "fig_phase_c.png": "Phase portrait (c), third segment",
}


def clip_limit(signals, quantile=99.0, margin=1.5):
    """The half-height of a clipped view: ``margin`` times the
    ``quantile`` of |y| over all samples, at most the true peak.

    Examples
    --------
    >>> y = np.ones(1000); y[500] = 100.0        # one spike
    >>> clip_limit([y]), clip_limit([y], quantile=100.0, margin=2.0)
    (1.5, 100.0)
    """
    a = np.abs(np.concatenate([np.ravel(s) for s in signals]))
    peak = float(a.max())
    lim = margin * float(np.percentile(a, quantile))
    return min(lim, peak) if lim > 0 else peak


def _peak_text(ax, T, lines, lim):
    """Note the true peak of the lines beside a clipped axes."""
    name, y = max(lines, key=lambda l: np.max(np.abs(l[1])))
    i = int(np.argmax(np.abs(y)))
    if abs(y[i]) > lim:
        note_outside(ax, f"clipped at ±{lim:.3g}: true peak {y[i]:.4g} at "
                     f"t = {T[i]:.3f} s ({name}); full scale below", 26)


def draw_figures(study, responses):
    """The paper's figures of ``responses`` (kind -> response), unsaved:
    file name -> figure, those the responses allow."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    T, d = scenario(study)
    figs = {}

    def decorate(ax, ylabel, switches=True):
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.5)
        if switches:
            for ts in study.switches:
                ax.axvline(ts, color="0.6", lw=0.8, zorder=1)

    note = subtitle(study, [k for k in responses
                            if k in ("flc-bndo", "flc-sldo")], 105)

    def finish(name, fig, ax_top, ax_bottom, title=note, xlabel="time [s]"):
        ax_bottom.set_xlabel(xlabel)
        for ax in fig.axes:
            if ax.get_legend_handles_labels()[0]:
                legend_outside(ax)
        fig.suptitle(FIGURES[name], fontsize=11, fontweight="bold")
        ax_top.set_title(title, fontsize=8.5)
        fig.tight_layout()
        figs[name] = fig

    def plot(ax, kind, signal, y, x=None, **kw):
        style = STYLE.get(kind, {"lw": 1.2, "ls": "-"}) | kw
        style.setdefault("label", LABEL.get(kind, kind))
        return ax.plot(T if x is None else x, y,
                       gid=f"{LABEL.get(kind, kind)}:{signal}", **style)

    for name, sig in (("fig_a_x1.png", "x1"), ("fig_b_x2.png", "x2"),
                      ("fig_f_q.png", "q")):
        kinds = [k for k in responses if sig in responses[k].output_labels]
        if not kinds:
            continue
        fig, ax = plt.subplots(figsize=(9, 4.4))
        for kind in kinds:
            plot(ax, kind, sig, responses[kind].outputs[sig])
        decorate(ax, sig)
        finish(name, fig, ax, ax)

    def spiky(name, lines, ylabel, extra=None):
        """Clipped main view, the true peak beside it, full scale below."""
        rows = [3, 1.4] + ([1.6] if extra else [])
        fig, axes = plt.subplots(len(rows), 1, sharex=True,
                                 figsize=(9, 2.8 + 1.5 * len(rows)),
                                 gridspec_kw={"height_ratios": rows})
        lim = clip_limit([y for _, y, _ in lines])
        for ax in axes[:2]:
            for kind, y, sig in lines:
                own = {"color": _SIGNAL_COLOR[sig], "ls": "-", "lw": 1.2,
                       "label": f"{_NAMES[sig]}, {LABEL[kind]}"} \
                    if extra else {}
                plot(ax, kind, sig, y, **own)
        axes[0].set_ylim(-1.1 * lim, 1.1 * lim)
        _peak_text(axes[0], T, [(LABEL[k], y) for k, y, _ in lines], lim)
        decorate(axes[0], ylabel + " (clipped)")
        decorate(axes[1], "full scale")
        if extra:
            kind, y, sig = extra
            plot(axes[2], kind, sig, y, label=f"{_NAMES[sig]} alone",
                 color=_SIGNAL_COLOR[sig], ls="-", lw=1.2)
            decorate(axes[2], f"{sig}, own scale")
        finish(name, fig, axes[0], axes[-1])

    spiky("fig_c_control.png",
          [(k, r.outputs["u"], "u") for k, r in responses.items()], "u")

    obs = [k for k in ("flc-bndo", "flc-sldo") if k in responses]
    if obs:
        fig, ax = plt.subplots(figsize=(9, 4.4))
        plot(ax, "-", "d", d, label="d", color="k", lw=3.0, zorder=1)
        for kind in obs:
            plot(ax, kind, "dhat", responses[kind].outputs["dhat"],
                 label=f"dhat, {kind[4:].upper()} ({LABEL[kind]})")
        decorate(ax, "disturbance")
        finish("fig_d_disturbance.png", fig, ax, ax)

    if "flc-sldo" in responses:
        y = responses["flc-sldo"].outputs
        spiky("fig_e_estimation.png", [("flc-sldo", y["tau_c"], "tau_c"),
                                       ("flc-sldo", y["tau_n"], "tau_n")],
              "estimation signal", extra=("flc-sldo", y["tau_n"], "tau_n"))

    for k, (a, b) in enumerate(study.segments):
        name, last = f"fig_phase_{'abc'[k]}.png", k == 2
        on = segment_mask(T, a, b, last=last)
        fig, ax = plt.subplots(figsize=(7.4, 5.4))
        for kind, r in responses.items():
            x1 = r.outputs["x1"][on]
            rate = r.outputs["x2"][on] + d[on]          # dx1/dt = x2 + d
            line, = plot(ax, kind, "x1", rate, x=x1)
            ax.plot(x1[:1], rate[:1], "o", color=line.get_color(), ms=6,
                    mfc="none", zorder=6)
        ax.plot(0, 0, "k+", ms=10, zorder=6)
        decorate(ax, "dx1/dt = x2 + d", switches=False)
        same = "; FLC, FLC-BNDO and FLC-SLDO coincide: widths and dashes " \
               "tell them apart" if k == 0 else ""
        finish(name, fig, ax, ax, f"t in [{a:g}, {b:g}{']' if last else ')'}"
               f" s; o = start, + = origin{same}\n"
               + subtitle(study, list(responses), 80), "x1")
    return figs


def save_figures(folder, figs, dpi=100):
    """Save figures (name -> figure) as PNG into ``folder`` and close
    them: the names written, `FIGURES`' first."""
    import matplotlib.pyplot as plt
    written = [n for n in FIGURES if n in figs] + \
        [n for n in figs if n not in FIGURES]
    for name in written:
        figs[name].savefig(folder / name, dpi=dpi)
        plt.close(figs[name])
    return written
