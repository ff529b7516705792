"""Figures of runs and journeys: speed over distance and the powertrain's state, as in the paper.

matplotlib is an optional extra (``pip install "fastrail[plot]"``); it is imported only when a
figure is drawn, so ``import fastrail`` never needs it. Every function returns a
:class:`matplotlib.figure.Figure` (made without pyplot, so nothing stays open behind the caller's
back and no display is needed) and writes a PNG when ``out`` is given. In Jupyter, run
``%matplotlib inline`` once and leave the figure as a cell's last expression to show it.

The speed limits are shaded from the line a result was computed on. A result does not hold the
:class:`~fastrail.Track` object, but its ``track_json`` holds its data: :func:`track_from_result`
rebuilds it, so a journey read back with :func:`fastrail.read_hdf5` plots without a re-run.
"""

import dataclasses
import json
import os

import numpy as np

from . import validation as val
from .kernels.codes import ACCEL, BRAKE, COAST, CRUISE, REGIME_NAMES
from .errors import FastrailError
from .results import JourneyResult, SectionResult

__all__ = ["PANELS", "fuel_vs_reserve", "plot_energy_flow", "limit_pieces", "paper_figures", "plot_journey", "plot_speed",
           "track_from_result"]

KMH_PER_M_S = 3.6
REGIME_COLOURS = {ACCEL: "tab:red", CRUISE: "tab:blue", COAST: "tab:green", BRAKE: "tab:orange"}
LIMIT_COLOUR = "0.86"
STATION_COLOUR = "0.6"
REFERENCE_STYLE = {"color": "black", "linestyle": "--", "linewidth": 0.9}
PANEL_HEIGHT_IN = 1.5
SPEED_HEIGHT_IN = 3.2
DPI = 110

# the paper's figures: name -> (file, title)
PAPER_FIGURES = {
    "fig5": ("fig5_diesel.png", "Fig. 5 - standard diesel vehicle: fuel-optimised and time-optimal trajectory"),
    "fig8": ("fig8_hybrid_time_optimal.png", "Fig. 8 - hybrid vehicle: time-optimal trajectory (purely "
             "diesel-driven)"),
    "fig9": ("fig9_hybrid_1.png", "Fig. 9 - hybrid vehicle: fuel-optimised trajectory, Hybrid 1 (p_va, x)"),
    "fig10": ("fig10_hybrid_2.png", "Fig. 10 - hybrid vehicle: fuel-optimised trajectory, Hybrid 2 (p_va, x, q)"),
}


def _mpl():
    """The matplotlib pieces used here, or a FastrailError that says how to install it."""
    try:
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure
        from matplotlib.patches import Patch
    except ImportError:
        raise FastrailError('plotting needs matplotlib, an optional extra: pip install "fastrail[plot]"') from None
    return Figure, LineCollection, Patch


# --- what to draw ------------------------------------------------------------------------------


def track_from_result(result):
    """Rebuild the line a journey was computed on from its stored data.

    Parameters
    ----------
    result : JourneyResult or str
        A journey (its ``track_json`` is used, e.g. one read by :func:`fastrail.read_hdf5`) or
        that JSON text itself.

    Returns
    -------
    Track
        The line, with the same subsections (and so the same speed-limit pieces) as when the
        journey was computed.
    """
    from .track import Track

    text = result.track_json if isinstance(result, JourneyResult) else result
    try:
        data = json.loads(text)
    except (TypeError, ValueError) as exc:
        raise FastrailError(f"the result's track data is not valid JSON ({exc})") from None
    if not isinstance(data, dict) or not data:
        raise FastrailError("the result carries no line data (track_json is empty); pass track=")
    known = {f.name for f in dataclasses.fields(Track)}
    return Track(**{k: v for k, v in data.items() if k in known})


def _legs(result, section):
    """[(offset_m, SectionResult)] to draw: a whole journey, one of its subsections, or one run."""
    if isinstance(result, SectionResult):
        if section is not None:
            raise FastrailError("section= selects a subsection of a JourneyResult; this is already one "
                                "SectionResult")
        legs = [(0.0, result)]
    elif isinstance(result, JourneyResult):
        if section is None:
            offsets = np.concatenate(([0.0], np.cumsum([s.distance_m for s in result.sections])[:-1]))
            legs = list(zip(offsets.tolist(), result.sections))
        else:
            k = val.integer("section", section, 0, len(result.sections) - 1)
            legs = [(0.0, result.sections[k])]
    else:
        raise FastrailError(f"expected a fastrail JourneyResult or SectionResult, got {type(result).__name__}")
    for _, s in legs:
        if s.trajectory is None:
            raise FastrailError(f"subsection {s.index} carries no trajectory to plot")
    return legs


def _track(result, track):
    """The Track to shade limits from: the given one, else rebuilt from a journey (None if none)."""
    if track is not None:
        from .solve.inputs import as_track

        return as_track(track)
    if isinstance(result, JourneyResult) and result.track_json not in ("", "{}"):
        return track_from_result(result)
    return None


def limit_pieces(result, track=None, section=None):
    """Speed-limit pieces along a journey (or one subsection) in its direction of travel.

    Parameters
    ----------
    result : JourneyResult or SectionResult
        What was run; a journey's subsections are laid end to end from 0 m.
    track : Track, str or path, optional
        The line; by default rebuilt from ``result.track_json`` (a SectionResult needs it).
    section : int, optional
        0-based subsection of a journey: its pieces only, from 0 m at its departure.

    Returns
    -------
    x_m, v_m_s : numpy.ndarray
        Piece starts and the limit from there [m, m/s]; the last entry closes the last piece
        (draw with ``step="post"``).
    """
    legs = _legs(result, section)
    trk = _track(result, track)
    if trk is None:
        raise FastrailError("a SectionResult holds no line data: pass track= to shade its speed limits")
    xs, vs = [], []
    for off, s in legs:
        if s.index >= len(trk.sections):
            raise FastrailError(f"the track has {len(trk.sections)} subsections; the result has subsection {s.index}")
        ts = trk.sections[s.index]
        if abs(ts.length_m - s.distance_m) > 1.0:
            raise FastrailError(f"the track does not match the result: subsection {s.index} is {ts.length_m:.0f} m "
                                f"long on the track and {s.distance_m:.0f} m in the result")
        xs.append(ts.limit_x_m + off)
        vs.append(ts.limit_v_m_s)
    end = legs[-1][0] + trk.sections[legs[-1][1].index].length_m
    return np.concatenate(xs + [[end]]), np.concatenate(vs + [vs[-1][-1:]])


def _join(parts):
    """Concatenate per-leg arrays with a NaN between legs (a break in the line)."""
    out = []
    for p in parts:
        if out:
            out.append([np.nan])
        out.append(p)
    return np.concatenate(out)


def _series(legs, column, scale_x):
    """x [display unit] and y of one column over all legs; a per-step column is held to the leg's end,
    one with a value more (a state with its end value) ends there."""
    xs, ys = [], []
    for off, s in legs:
        tr = s.trajectory
        y = column(s)
        xs.append((off + np.append(tr.s_m, tr.s_end_m)) * scale_x)
        ys.append(y if y.size == len(tr) + 1 else np.append(y, y[-1:]))
    return _join(xs), _join(ys)


def _speed_points(off, s, scale_x):
    tr = s.trajectory
    return (off + np.append(tr.s_m, tr.s_end_m)) * scale_x, np.append(tr.v_m_s, 0.0) * KMH_PER_M_S


def _fuel_column(s):
    tr = s.trajectory
    if s.fuel_density_kg_l is None:  # simple vehicle: the rate is a power [W]
        return tr.fuel_rate / 1e3
    return tr.fuel_rate * 3600.0 / s.fuel_density_kg_l


def _hybrid_only(getter):
    """A panel column that is None for a run without a battery."""
    def column(s):
        return getter(s.trajectory) if s.trajectory.is_hybrid else None
    return column


# panel name -> (axis label, column of a SectionResult (None where the run has none), step-wise)
PANELS = {
    "gear": ("gear [-]", lambda s: s.trajectory.gear.astype(float), True),
    "engine_speed": ("engine [rpm]", lambda s: s.trajectory.engine_speed_rpm, True),
    "fuel_rate": ("fuel [l/h]", _fuel_column, True),
    "soc": ("SOC [-]", lambda s: np.append(s.trajectory.soc, s.soc_end) if s.trajectory.is_hybrid else None, False),
    "mg_power": ("M/G per unit [kW]", _hybrid_only(lambda tr: tr.mg_power_w / 1e3), True),
    "battery_power": ("battery per unit [kW]", _hybrid_only(lambda tr: tr.battery_power_w / 1e3), True),
    "mode": ("mode [-]", _hybrid_only(lambda tr: tr.mode.astype(float)), True),
}


def _default_panels(legs):
    s = legs[0][1]
    if s.fuel_density_kg_l is None:  # simple vehicle: no gearbox, no engine
        return ("speed", "fuel_rate")
    base = ("speed", "gear", "engine_speed", "fuel_rate")
    if not np.any(s.trajectory.engine_speed_rad_s):  # an engine fuel map without speeds (recorded as 0)
        base = ("speed", "fuel_rate")
    return base + ("soc", "mg_power") if s.trajectory.is_hybrid else base


# --- drawing ------------------------------------------------------------------------------------


def _frame(result, section):
    """What to draw and its distance axis: (legs, x scale, x label, figure width [in]); km for a
    journey, m for one subsection drawn alone."""
    legs = _legs(result, section)
    if section is not None or isinstance(result, SectionResult):
        return legs, 1.0, "distance [m]", 9.0
    return legs, 1e-3, "distance [km]", 13.0


def _label(result):
    return result.kind if isinstance(result, JourneyResult) else f"subsection {result.index}"


def _describe(result, section):
    """Title words: what ran, its time and fuel (or energy)."""
    if isinstance(result, JourneyResult) and section is None:
        where = f"{result.vehicle_name} on {result.track_name}"
        what = result
    else:
        what = result if isinstance(result, SectionResult) else result.sections[section]
        where = f"subsection {what.index}: {what.origin} -> {what.destination}"
    cost = f"{what.fuel_l:.1f} l" if what.fuel_l is not None else f"{what.energy_kwh:.1f} kWh"
    kind = result.kind if isinstance(result, JourneyResult) else "run"
    return f"{where} - {kind}: {what.time_s:.0f} s, {cost}"


def _stations(legs):
    first = legs[0][1]
    xs = [legs[0][0]] + [off + s.distance_m for off, s in legs]
    return xs, [first.origin] + [s.destination for _, s in legs]


def _mark_stations(axes, legs, scale_x):
    xs, names = _stations(legs)
    xs = [x * scale_x for x in xs]
    for ax in axes:
        for x in xs:
            ax.axvline(x, color=STATION_COLOUR, linewidth=0.5, zorder=0.5)
    top = axes[0].secondary_xaxis("top")
    top.set_xticks(xs, labels=names, rotation=90, fontsize=6 if len(xs) > 8 else 8)
    top.tick_params(length=2, pad=1)


def _draw_speed(ax, result, reference, track, section, scale_x):
    _, LineCollection, Patch = _mpl()
    legs = _legs(result, section)
    handles = []
    trk = _track(result, track)
    v_top = max(float(np.max(s.trajectory.v_m_s)) for _, s in legs) * KMH_PER_M_S
    if trk is not None:
        x, v = limit_pieces(result, trk, section)
        ax.fill_between(x * scale_x, v * KMH_PER_M_S, step="post", color=LIMIT_COLOUR, linewidth=0, zorder=0)
        v_top = max(v_top, float(v.max()) * KMH_PER_M_S)
        handles.append(Patch(color=LIMIT_COLOUR, label="speed limit"))
    segments, colours = [], []
    for off, s in legs:
        px, py = _speed_points(off, s, scale_x)
        pts = np.column_stack((px, py))
        segments.append(np.stack((pts[:-1], pts[1:]), axis=1))
        colours += [REGIME_COLOURS.get(int(r), "grey") for r in s.trajectory.regime]
    ax.add_collection(LineCollection(np.concatenate(segments), colors=colours, linewidths=1.3, zorder=2))
    present = {int(r) for _, s in legs for r in s.trajectory.regime}
    shown = [r for r in REGIME_COLOURS if r in present]
    handles += [Patch(color=REGIME_COLOURS[r], label=(f"{_label(result)}: " if i == 0 else "") + REGIME_NAMES[r])
                for i, r in enumerate(shown)]
    if reference is not None:
        ref_legs = _matching_legs(reference, section, legs)
        x, y = _join_speed(ref_legs, scale_x)
        (line,) = ax.plot(x, y, zorder=1, label=_label(reference), **REFERENCE_STYLE)
        handles.append(line)
    ax.set_xlim(legs[0][0] * scale_x, (legs[-1][0] + legs[-1][1].distance_m) * scale_x)
    ax.set_ylim(0.0, 1.3 * v_top)
    ax.set_ylabel("speed [km/h]")
    ax.legend(handles=handles, loc="upper right", ncol=min(len(handles), 6), fontsize=7, frameon=False)
    return legs


def _join_speed(legs, scale_x):
    pts = [_speed_points(off, s, scale_x) for off, s in legs]
    return _join([p[0] for p in pts]), _join([p[1] for p in pts])


def _matching_legs(reference, section, legs):
    ref = _legs(reference, section)
    if len(ref) != len(legs) or any(abs(a[1].distance_m - b[1].distance_m) > 1.0 for a, b in zip(ref, legs)):
        raise FastrailError("reference must be a run of the same line (same subsections) as the result")
    return ref


def _draw_panel(ax, name, result, reference, section, scale_x):
    label, column, steps = PANELS[name]
    legs = _legs(result, section)
    main = [(off, s) for off, s in legs if column(s) is not None]
    if not main:
        raise FastrailError(f"panel {name!r} needs a hybrid run; {_label(result)} has no battery")
    if name == "fuel_rate" and legs[0][1].fuel_density_kg_l is None:
        label = "power [kW]"
    draw = {"drawstyle": "steps-post"} if steps else {}
    x, y = _series(main, column, scale_x)
    ax.plot(x, y, color="tab:blue", linewidth=0.9, label=_label(result), zorder=2, **draw)
    if reference is not None:
        ref = [(off, s) for off, s in _matching_legs(reference, section, legs) if column(s) is not None]
        if ref:
            x, y = _series(ref, column, scale_x)
            ax.plot(x, y, label=_label(reference), zorder=1, **draw, **REFERENCE_STYLE)
    ax.set_ylabel(label, fontsize=8)
    ax.tick_params(labelsize=7)
    if name == "gear":
        ax.yaxis.get_major_locator().set_params(integer=True)


def _title(ax, own_figure, text):
    """The title over a figure made here, or over the caller's axes only."""
    if own_figure:
        ax.figure.suptitle(text, fontsize=10)
    else:
        ax.set_title(text, fontsize=10)


def _finish(fig, out, dpi):
    if out is not None:
        fig.savefig(os.fspath(out), dpi=dpi)
    return fig


def plot_speed(result, reference=None, track=None, section=None, ax=None, out=None, title=None, dpi=DPI):
    """Speed over distance with the speed limits shaded, the regimes coloured, the stations marked.

    The paper's Fig. 5: the run's speed coloured by regime (accelerate, cruise, coast, brake), the
    limits of the line as a grey area, another run (e.g. the time-optimal one) as a dashed line.

    Parameters
    ----------
    result : JourneyResult or SectionResult
        The run to draw, coloured by regime; a journey's subsections are laid end to end.
    reference : JourneyResult or SectionResult, optional
        A second run of the same line drawn as a dashed line (e.g. :func:`fastrail.time_optimal`).
    track : Track, str or path, optional
        The line for the limits; by default rebuilt from ``result.track_json``. A SectionResult
        is drawn without limits unless it is given.
    section : int, optional
        0-based subsection of a journey to draw alone (distance in metres from its departure).
    ax : matplotlib.axes.Axes, optional
        Draw into these axes instead of a new figure.
    out : str or path, optional
        Also write the figure to this PNG file.
    title : str, optional
        Figure title; by default the run, its time [s] and its fuel [l].
    dpi : float
        Resolution of the PNG [dots per inch].

    Returns
    -------
    matplotlib.figure.Figure
    """
    Figure, _, _ = _mpl()
    legs, scale_x, xlabel, width = _frame(result, section)
    own = ax is None
    if own:
        ax = Figure(figsize=(width, SPEED_HEIGHT_IN + 0.8), layout="constrained").add_subplot()
    _draw_speed(ax, result, reference, track, section, scale_x)
    _mark_stations([ax], legs, scale_x)
    ax.set_xlabel(xlabel)
    _title(ax, own, title if title is not None else _describe(result, section))
    return _finish(ax.figure, out, dpi)


def plot_journey(result, reference=None, track=None, section=None, panels=None, out=None, title=None, dpi=DPI):
    """Speed over distance on top, with stacked panels of the powertrain's state below.

    Parameters
    ----------
    result : JourneyResult or SectionResult
        The run to draw (the speed coloured by regime).
    reference : JourneyResult or SectionResult, optional
        A second run of the same line overlaid dashed in every panel (e.g. the time-optimal run).
    track : Track, str or path, optional
        The line for the speed limits; by default rebuilt from ``result.track_json``.
    section : int, optional
        0-based subsection of a journey to draw alone (distance in metres from its departure).
    panels : sequence of str, optional
        Panels from top to bottom: ``"speed"`` and the keys of :data:`PANELS` (``"gear"``,
        ``"engine_speed"`` [rpm], ``"fuel_rate"`` [l/h; kW for a simple vehicle], ``"soc"``,
        ``"mg_power"`` [kW], ``"battery_power"`` [kW], ``"mode"``). By default speed, gear,
        engine speed and fuel rate, and SOC and M/G power for a hybrid run.
    out : str or path, optional
        Also write the figure to this PNG file.
    title : str, optional
        Figure title; by default the run, its time [s] and its fuel [l].
    dpi : float
        Resolution of the PNG [dots per inch].

    Returns
    -------
    matplotlib.figure.Figure
    """
    Figure, _, _ = _mpl()
    legs, scale_x, xlabel, width = _frame(result, section)
    panels = tuple(_default_panels(legs) if panels is None else panels)
    allowed = ("speed",) + tuple(PANELS)
    for p in panels:
        if p not in allowed:
            raise FastrailError(f"unknown panel {p!r}; allowed: {', '.join(allowed)}")
    if not panels:
        raise FastrailError(f"panels must name at least one of: {', '.join(allowed)}")
    heights = [SPEED_HEIGHT_IN if p == "speed" else PANEL_HEIGHT_IN for p in panels]
    fig = Figure(figsize=(width, sum(heights) + 0.9), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False, height_ratios=heights)[:, 0]
    for ax, p in zip(axes, panels):
        if p == "speed":
            _draw_speed(ax, result, reference, track, section, scale_x)
        else:
            _draw_panel(ax, p, result, reference, section, scale_x)
    if "speed" not in panels:
        axes[0].set_xlim(legs[0][0] * scale_x, (legs[-1][0] + legs[-1][1].distance_m) * scale_x)
    _mark_stations(list(axes), legs, scale_x)
    axes[-1].set_xlabel(xlabel)
    fig.suptitle(title if title is not None else _describe(result, section), fontsize=10)
    return _finish(fig, out, dpi)


def _cost(value):
    """A fuel figure: a number, or a result's fuel [l] (its energy [kWh] for a simple vehicle)."""
    if isinstance(value, (JourneyResult, SectionResult)):
        return value.fuel_l if value.fuel_l is not None else value.energy_kwh
    return value


def fuel_vs_reserve(reserves, fuels, ax=None, out=None, title=None, ylabel=None, dpi=DPI):
    """Fuel over the running-time reserve: the price of punctuality.

    Parameters
    ----------
    reserves : sequence of float
        Running-time reserves as fractions of the time-optimal running time [-] (0.10 = 10 %).
    fuels : sequence or dict
        Fuel of the journey at each reserve [l] (numbers, or results whose ``fuel_l`` is used);
        or a dict {curve label: such a sequence} for several curves.
    ax : matplotlib.axes.Axes, optional
        Draw into these axes instead of a new figure.
    out : str or path, optional
        Also write the figure to this PNG file.
    title : str, optional
        Figure title.
    ylabel : str, optional
        Label of the fuel axis; default "fuel [l]", or "energy [kWh]" for results of a simple
        vehicle.
    dpi : float
        Resolution of the PNG [dots per inch].

    Returns
    -------
    matplotlib.figure.Figure
    """
    Figure, _, _ = _mpl()
    r = val.array("reserves", reserves, 0.0, 10.0)
    curves = fuels if isinstance(fuels, dict) else {None: fuels}
    if not curves:
        raise FastrailError("fuels must hold at least one curve")
    own = ax is None
    if own:
        ax = Figure(figsize=(6.0, 4.0), layout="constrained").add_subplot()
    energy = all(isinstance(v, (JourneyResult, SectionResult)) and v.fuel_l is None
                 for values in curves.values() for v in values)
    for label, values in curves.items():
        name = "fuels" if label is None else f"fuels[{label!r}]"
        y = val.array(name, [_cost(v) for v in values])
        if y.size != r.size:
            raise FastrailError(f"{name} has {y.size} values for {r.size} reserves")
        order = np.argsort(r)
        ax.plot(100.0 * r[order], y[order], marker="o", label=label)
    ax.set_xlabel("running-time reserve [%]")
    ax.set_ylabel(ylabel if ylabel is not None else ("energy [kWh]" if energy else "fuel [l]"))
    ax.grid(True, linewidth=0.4, alpha=0.6)
    if not (len(curves) == 1 and None in curves):
        ax.legend(fontsize=8)
    if title is not None:
        _title(ax, own, title)
    return _finish(ax.figure, out, dpi)


def plot_energy_flow(flow, ax=None, out=None, title=None, dpi=DPI):
    """The energy-flow account as stacked bars: per block, its inputs (left bar) against its outputs,
    losses and residual (right bar, the residual hatched), in kWh.

    Parameters
    ----------
    flow : fastrail.energy.EnergyFlow
        The account (``journey.energy_flow()``, ``section.energy_flow(vehicle)``).
    ax : matplotlib.axes.Axes, optional
        Draw into these axes instead of a new figure.
    out : str or path, optional
        Also write the figure to this PNG file.
    title : str, optional
        Figure title; by default the account's.
    dpi : float
        Resolution of the PNG [dots per inch].

    Returns
    -------
    matplotlib.figure.Figure
    """
    Figure, _, Patch = _mpl()
    blocks = flow.blocks()
    own = ax is None
    if own:
        ax = Figure(figsize=(9.0, 1.0 + 1.1 * len(blocks)), layout="constrained").add_subplot()
    colours = {"in": "tab:blue", "out": "tab:green", "loss": "tab:red"}
    ticks, names = [], []
    for k, (name, total_in, lines) in enumerate(blocks):
        y = -2.6 * k
        # a negative residual (outputs and losses exceed the inputs) is drawn on the inputs' bar
        neg = lines[-1].kwh < 0.0
        for row, roles in ((y + 0.5, ("in", "residual") if neg else ("in",)),
                           (y - 0.5, ("out", "loss") if neg else ("out", "loss", "residual"))):
            left = 0.0
            for ln in lines:
                if ln.role not in roles or ln.kwh == 0.0:
                    continue
                style = ({"facecolor": "white", "edgecolor": "black", "hatch": "///"} if ln.role == "residual"
                         else {"color": colours[ln.role], "edgecolor": "white", "alpha": 0.85})
                width = abs(ln.kwh) if ln.role == "residual" else ln.kwh
                ax.barh(row, width, left=left, height=0.9, linewidth=0.6, **style)
                if ln.role != "residual" and abs(ln.kwh) >= 0.12 * max(abs(total_in), 1e-9):
                    ax.text(left + 0.5 * width, row, ln.label.split(",")[0].split(":")[-1].strip()[:26],
                            ha="center", va="center", fontsize=6.5, clip_on=True)
                left += width
        ticks.append(y)
        names.append(name.split(" (")[0] + f"\nresidual {lines[-1].kwh:.2f} kWh ({lines[-1].percent:.2f} %)")
    ax.set_yticks(ticks, names, fontsize=7.5)
    ax.set_xlabel("energy [kWh]")
    ax.axvline(0.0, color="black", linewidth=0.6)
    ax.grid(True, axis="x", linewidth=0.4, alpha=0.6)
    ax.legend(handles=[Patch(color=colours["in"], label="input"), Patch(color=colours["out"], label="output"),
                       Patch(color=colours["loss"], label="loss"),
                       Patch(facecolor="white", edgecolor="black", hatch="///", label="residual")],
              fontsize=7, loc="lower right")
    _title(ax, own, title if title is not None else flow.title)
    return _finish(ax.figure, out, dpi)


def paper_figures(folder, fastest, optimised, hybrid_fastest, hybrid_1, hybrid_2, dpi=DPI):
    """Write the equivalents of the paper's Figs. 5, 8, 9 and 10 as PNG files.

    Parameters
    ----------
    folder : str or path
        Folder for the PNGs (created if missing).
    fastest : JourneyResult
        Time-optimal diesel journey (dashed in Fig. 5).
    optimised : JourneyResult
        Fuel-optimised diesel journey (Fig. 5).
    hybrid_fastest : JourneyResult
        Time-optimal hybrid journey (Fig. 8; dashed in Figs. 9 and 10).
    hybrid_1 : JourneyResult
        Hybrid 1: p_va and x optimised (Fig. 9).
    hybrid_2 : JourneyResult
        Hybrid 2: also the braking-force factor q (Fig. 10).
    dpi : float
        Resolution of the PNGs [dots per inch].

    Returns
    -------
    dict
        Figure name (``"fig5"``, ``"fig8"``, ``"fig9"``, ``"fig10"``) -> path of its PNG.
    """
    folder = os.fspath(folder)
    os.makedirs(folder, exist_ok=True)
    hybrid_panels = ("speed", "soc", "mg_power")
    jobs = {
        "fig5": lambda out, title: plot_speed(optimised, reference=fastest, out=out, title=title, dpi=dpi),
        "fig8": lambda out, title: plot_speed(hybrid_fastest, out=out, title=title, dpi=dpi),
        "fig9": lambda out, title: plot_journey(hybrid_1, reference=hybrid_fastest, panels=hybrid_panels, out=out,
                                                title=title, dpi=dpi),
        "fig10": lambda out, title: plot_journey(hybrid_2, reference=hybrid_fastest, panels=hybrid_panels, out=out,
                                                 title=title, dpi=dpi),
    }
    paths = {}
    for name, (filename, title) in PAPER_FIGURES.items():
        paths[name] = os.path.join(folder, filename)
        jobs[name](paths[name], title)
    return paths
