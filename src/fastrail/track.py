"""Lines as frozen, validated data, and their subsections in local coordinates.

A :class:`Track` holds stations, speed limits per direction, gradients and dwell times in line
coordinates (metres from the first station). A journey is forth then back (or forth only); each
run between two stops is a :class:`Section` whose arrays start at 0 at its departure station, in
its own direction of travel.
"""

from dataclasses import dataclass

import numpy as np

from . import validation as val
from .errors import FastrailError

KMH = 1.0 / 3.6
GRADE_MAX = 0.1  # 100 permille: steeper is not a railway


def _pieces(name, pieces, with_value_range):
    lo, hi, lo_open = with_value_range
    out = []
    try:
        items = list(pieces)
    except TypeError:
        raise FastrailError(f"{name} must be a list of (start_m, end_m, value) pieces") from None
    for i, p in enumerate(items):
        try:
            a, b, v = p
        except (TypeError, ValueError):
            raise FastrailError(f"{name}[{i}] must be (start_m, end_m, value), got {p!r}") from None
        a = val.number(f"{name}[{i}].start_m", a)
        b = val.number(f"{name}[{i}].end_m", b)
        v = val.number(f"{name}[{i}].value", v, lo, hi, lo_open=lo_open)
        if b <= a:
            raise FastrailError(f"{name}[{i}]: end_m = {b:g} must be greater than start_m = {a:g}")
        out.append((a, b, v))
    return tuple(out)


def _check_cover(name, pieces, start, end):
    if not pieces:
        raise FastrailError(f"{name} must cover the line [{start:g}, {end:g}] m; got no pieces")
    ps = sorted(pieces)
    if abs(ps[0][0] - start) > 1e-6 or abs(ps[-1][1] - end) > 1e-6:
        raise FastrailError(
            f"{name} must cover the line from {start:g} to {end:g} m; it covers {ps[0][0]:g} to {ps[-1][1]:g} m"
        )
    for (a0, b0, _), (a1, _, _) in zip(ps, ps[1:]):
        if abs(a1 - b0) > 1e-6:
            kind = "an overlap" if a1 < b0 else "a gap"
            raise FastrailError(f"{name} has {kind} between {min(a1, b0):g} and {max(a1, b0):g} m")
    return tuple(ps)


@dataclass(frozen=True)
class Section:
    """One subsection (stop to stop) in local coordinates of its direction of travel."""

    index: int
    origin: str
    destination: str
    direction: int  # +1 forth, -1 back
    length_m: float
    limit_x_m: np.ndarray  # piece starts, first = 0
    limit_v_m_s: np.ndarray
    grade_x_m: np.ndarray  # piece starts, first = 0
    grade: np.ndarray  # rise / run in the direction of travel
    target_x_m: np.ndarray  # braking targets: limit drops, then the stop
    target_v_m_s: np.ndarray
    dwell_after_s: float  # standing time at the destination before the next section (0 at the end)
    v_start_m_s: float = 0.0  # departure speed (benchmark lines); the arrival speed is target_v_m_s[-1]

    @property
    def v_end_m_s(self):
        return float(self.target_v_m_s[-1])

    @property
    def max_limit_m_s(self):
        return float(self.limit_v_m_s.max())


@dataclass(frozen=True, eq=False)
class Track:
    """A line: stations, speed limits (per direction), gradients, dwell times.

    ``speed_limits`` and ``speed_limits_back`` are ``(start_m, end_m, v_m_s)`` pieces covering the
    line in line coordinates; ``gradients`` are ``(start_m, end_m, grade)`` pieces, grade =
    rise/run, positive uphill in the forth direction, level where no piece is given. ``dwell_s``
    is one value for every stop or one per station.

    Non-zero start or end speeds describe one run through (benchmark lines): they need
    ``return_journey=False`` and no dwell at intermediate stations, and with intermediate stations
    the train passes them at one speed, so ``v_start_m_s`` must equal ``v_end_m_s`` there.

    Parameters
    ----------
    stations_m : sequence of float
        Station positions along the line, strictly increasing [m].
    speed_limits : sequence of (float, float, float)
        ``(start_m, end_m, v_m_s)`` pieces covering the line without gaps, forth direction
        [m, m, m/s].
    gradients : sequence of (float, float, float)
        ``(start_m, end_m, grade)`` pieces, grade = rise / run, positive uphill forth
        [m, m, -]; level where none is given.
    dwell_s : float or sequence of float
        Standing time at each stop: one value for all, or one per station [s].
    names : sequence of str, optional
        Station names (default "station 0", "station 1", ...).
    speed_limits_back : sequence of (float, float, float), optional
        Pieces for the back direction, in the same line coordinates [m, m, m/s]; default: as forth.
    return_journey : bool
        True: the journey runs forth and back; False: forth only.
    name : str
        Name shown in results.
    v_start_m_s : float
        Departure speed of every subsection, for single-run benchmark lines [m/s]; at most the
        speed limit at the departure station.
    v_end_m_s : float
        Arrival speed at every station (the final braking target), for benchmark lines [m/s]; at
        most the speed limit before the station.
    """

    stations_m: tuple
    speed_limits: tuple
    gradients: tuple = ()
    dwell_s: object = 0.0
    names: tuple = None
    speed_limits_back: tuple = None
    return_journey: bool = True
    name: str = "custom"
    v_start_m_s: float = 0.0
    v_end_m_s: float = 0.0

    def __post_init__(self):
        st = val.array("stations_m", self.stations_m, min_len=2, increasing=True)
        object.__setattr__(self, "stations_m", tuple(float(x) for x in st))
        start, end = st[0], st[-1]
        lim = _check_cover("speed_limits", _pieces("speed_limits", self.speed_limits, (0.0, 150.0, True)),
                           start, end)
        object.__setattr__(self, "speed_limits", lim)
        if self.speed_limits_back is None:
            object.__setattr__(self, "speed_limits_back", lim)
        else:
            back = _check_cover("speed_limits_back",
                                _pieces("speed_limits_back", self.speed_limits_back, (0.0, 150.0, True)),
                                start, end)
            object.__setattr__(self, "speed_limits_back", back)
        grd = tuple(sorted(_pieces("gradients", self.gradients, (-GRADE_MAX, GRADE_MAX, False))))
        for i, (a, b, _) in enumerate(grd):
            if a < start - 1e-6 or b > end + 1e-6:
                raise FastrailError(f"gradients[{i}] = ({a:g}, {b:g}) lies outside the line [{start:g}, {end:g}] m")
            if i and a < grd[i - 1][1] - 1e-6:
                raise FastrailError(f"gradients overlap between {a:g} and {grd[i - 1][1]:g} m")
        object.__setattr__(self, "gradients", grd)
        n = len(st)
        if np.ndim(self.dwell_s) == 0:
            dw = np.full(n, val.number("dwell_s", self.dwell_s, 0.0, 86400.0))
        else:
            dw = val.array("dwell_s", self.dwell_s, 0.0, 86400.0)
            if dw.size != n:
                raise FastrailError(f"dwell_s must be one number or one per station ({n}), got {dw.size}")
        object.__setattr__(self, "dwell_s", tuple(float(x) for x in dw))
        if self.names is None:
            object.__setattr__(self, "names", tuple(f"station {i}" for i in range(n)))
        else:
            names = tuple(str(x) for x in self.names)
            if len(names) != n:
                raise FastrailError(f"names must give one name per station ({n}), got {len(names)}")
            object.__setattr__(self, "names", names)
        if not isinstance(self.return_journey, bool):
            raise FastrailError(f"return_journey must be true or false, got {self.return_journey!r}")
        self._check_run_through()
        object.__setattr__(self, "_sections", self._build_sections())
        # asked on every library call (solve.inputs.on_line): computed once, the track is frozen
        object.__setattr__(self, "_max_limit_m_s", max(sec.max_limit_m_s for sec in self._sections))
        for sec in self._sections:
            lim0, lim1 = float(sec.limit_v_m_s[0]), float(sec.limit_v_m_s[-1])
            if self.v_start_m_s > lim0 + 1e-9:
                raise FastrailError(f"v_start_m_s = {self.v_start_m_s:g} exceeds the speed limit {lim0:g} m/s at "
                                    f"{sec.origin} (allowed range [0, {lim0:g}])")
            if self.v_end_m_s > lim1 + 1e-9:
                raise FastrailError(f"v_end_m_s = {self.v_end_m_s:g} exceeds the speed limit {lim1:g} m/s before "
                                    f"{sec.destination} (allowed range [0, {lim1:g}])")

    def _check_run_through(self):
        v0 = val.number("v_start_m_s", self.v_start_m_s, 0.0, 150.0)
        v1 = val.number("v_end_m_s", self.v_end_m_s, 0.0, 150.0)
        object.__setattr__(self, "v_start_m_s", v0)
        object.__setattr__(self, "v_end_m_s", v1)
        if v0 == 0.0 and v1 == 0.0:
            return
        if self.return_journey:
            raise FastrailError("v_start_m_s / v_end_m_s other than 0 describe a single run through (benchmark "
                                "lines): set return_journey = false")
        inner = self.dwell_s[1:-1]
        if any(d > 0.0 for d in inner):
            raise FastrailError("v_start_m_s / v_end_m_s other than 0: the train passes intermediate stations "
                                "without stopping, so their dwell_s must be 0")
        if len(self.stations_m) > 2 and v0 != v1:
            raise FastrailError(f"v_start_m_s = {v0:g} and v_end_m_s = {v1:g} differ: with intermediate stations "
                                "the train passes them at one speed, so they must be equal")

    @property
    def length_m(self):
        return self.stations_m[-1] - self.stations_m[0]

    @property
    def sections(self):
        """The journey's subsections in journey order (forth, then back)."""
        return self._sections

    @property
    def max_limit_m_s(self):
        """The highest speed limit of the journey [m/s]."""
        return self._max_limit_m_s

    @property
    def journey_length_m(self):
        return float(sum(s.length_m for s in self._sections))

    def _build_sections(self):
        st = self.stations_m
        n = len(st)
        legs = [(i, i + 1) for i in range(n - 1)]
        if self.return_journey:
            legs += [(i, i - 1) for i in range(n - 1, 0, -1)]
        out = []
        for k, (i, j) in enumerate(legs):
            dwell = self.dwell_s[j] if k < len(legs) - 1 else 0.0
            out.append(self._section(k, i, j, dwell))
        return tuple(out)

    def _section(self, index, i, j, dwell):
        st = self.stations_m
        direction = 1 if j > i else -1
        a, b = min(st[i], st[j]), max(st[i], st[j])
        length = b - a

        def local(x):
            return x - st[i] if direction > 0 else st[i] - x

        pieces = self.speed_limits if direction > 0 else self.speed_limits_back
        lim = sorted((local(max(p0, a) if direction > 0 else min(p1, b)), v)
                     for p0, p1, v in pieces if p1 > a + 1e-9 and p0 < b - 1e-9)
        lx, lv = [], []
        for x, v in lim:
            if lv and v == lv[-1]:
                continue
            lx.append(max(x, 0.0))
            lv.append(v)
        local_grades = []
        for p0, p1, g in self.gradients:
            if p1 > a + 1e-9 and p0 < b - 1e-9:
                x0, x1 = sorted((local(max(p0, a)), local(min(p1, b))))
                local_grades.append((x0, x1, g * direction))
        # level (0) wherever no piece is given; a later cut at the same place overrides
        cuts = [(0.0, 0.0)]
        for x0, x1, g in sorted(local_grades):
            cuts += [(max(x0, 0.0), g), (x1, 0.0)]
        gx, gg = [], []
        for x, g in cuts:
            if x >= length - 1e-9:
                continue
            if gx and x <= gx[-1] + 1e-9:
                gg[-1] = g
            elif gg and g == gg[-1]:
                continue
            else:
                gx.append(x)
                gg.append(g)
        tx = [x for x, v, v_prev in zip(lx[1:], lv[1:], lv[:-1]) if v < v_prev]
        tv = [v for v, v_prev in zip(lv[1:], lv[:-1]) if v < v_prev]
        tx.append(length)
        tv.append(self.v_end_m_s)
        f64 = np.float64
        return Section(
            index=index, origin=self.names[i], destination=self.names[j], direction=direction,
            length_m=float(length),
            limit_x_m=np.array(lx, f64), limit_v_m_s=np.array(lv, f64),
            grade_x_m=np.array(gx, f64), grade=np.array(gg, f64),
            target_x_m=np.array(tx, f64), target_v_m_s=np.array(tv, f64),
            dwell_after_s=float(dwell), v_start_m_s=self.v_start_m_s,
        )

    def dwell_total_s(self):
        """Standing time of the whole journey at its intermediate stops [s]."""
        return float(sum(s.dwell_after_s for s in self._sections))


