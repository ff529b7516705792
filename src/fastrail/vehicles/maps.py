"""Operating maps of a tractive-effort vehicle, as frozen, validated data.

* :class:`EfficiencyMap`: efficiency from the energy input to the wheel over (speed, tractive effort),
  interpolated bilinearly on its axes and clamped at their ends.
* :class:`EngineFuelMap`: a diesel engine's fuel rate over the engine power it delivers (the power
  at 0 is idling), piecewise linear, continued beyond its last point along its last segment (the
  Willans line: fuel rate is close to affine in power at high load, Heywood, *Internal Combustion
  Engine Fundamentals*, 1988, sec. 2.7).
"""

import dataclasses
from dataclasses import dataclass

import numpy as np

from .. import validation as val
from ..errors import FastrailError


def _axis(name, values, lo, hi):
    if isinstance(values, (str, bytes)):
        raise FastrailError(f"{name} must be a list of numbers, got {values!r}")
    try:
        items = list(values)
    except TypeError:
        raise FastrailError(f"{name} must be a list of numbers, got {values!r}") from None
    if not items:
        raise FastrailError(f"{name} must hold at least one value, got none")
    out = tuple(val.number(f"{name}[{i}]", x, lo, hi) for i, x in enumerate(items))
    for i in range(1, len(out)):
        if out[i] <= out[i - 1]:
            raise FastrailError(f"{name} must be strictly increasing, but {name}[{i}] = {out[i]:g} follows "
                                f"{out[i - 1]:g}")
    return out


@dataclass(frozen=True)
class EfficiencyMap:
    """Efficiency from the energy input (the supply, or the engine shaft) to the wheel over the
    operating point (speed, tractive effort at the wheel).

    Bilinear interpolation between the nodes, clamped beyond the first and last value of each axis
    (the value at the nearest edge). A map of one speed and one effort is a constant.

    Parameters
    ----------
    speeds_m_s : sequence of float
        Speed axis, strictly increasing, in [0, 150] [m/s].
    efforts_n : sequence of float
        Tractive-effort axis, strictly increasing, in [0, 1e7] [N].
    efficiency : sequence of sequence of float
        ``efficiency[i][j]`` at ``speeds_m_s[i]``, ``efforts_n[j]``, each in [0.01, 1] [-].
    """

    speeds_m_s: tuple
    efforts_n: tuple
    efficiency: tuple

    def __post_init__(self):
        v = _axis("efficiency_map.speeds_m_s", self.speeds_m_s, 0.0, 150.0)
        f = _axis("efficiency_map.efforts_n", self.efforts_n, 0.0, 1e7)
        rows = self.efficiency
        if isinstance(rows, np.ndarray):
            rows = rows.tolist()
        if isinstance(rows, (str, bytes)) or not hasattr(rows, "__len__") or len(rows) != len(v):
            raise FastrailError(f"efficiency_map.efficiency must be {len(v)} rows (one per speed) of {len(f)} "
                                f"values (one per effort), got {self.efficiency!r}")
        table = []
        for i, row in enumerate(rows):
            if isinstance(row, (str, bytes)) or not hasattr(row, "__len__") or len(row) != len(f):
                raise FastrailError(f"efficiency_map.efficiency[{i}] must hold {len(f)} values (one per effort), "
                                    f"got {row!r}")
            # an efficiency of 0 would make the energy infinite; below 1 % is no drive
            table.append(tuple(val.number(f"efficiency_map.efficiency[{i}][{j}]", x, 0.01, 1.0)
                               for j, x in enumerate(row)))
        object.__setattr__(self, "speeds_m_s", v)
        object.__setattr__(self, "efforts_n", f)
        object.__setattr__(self, "efficiency", tuple(table))

    @classmethod
    def constant(cls, efficiency):
        """The map of a constant efficiency.

        Parameters
        ----------
        efficiency : float
            The efficiency [-].
        """
        return cls(speeds_m_s=(0.0,), efforts_n=(0.0,), efficiency=((efficiency,),))

    def at(self, v_m_s, force_n):
        """Efficiency, bilinear on the axes and clamped at their ends [-].

        Parameters
        ----------
        v_m_s : float or numpy.ndarray
            Speed [m/s].
        force_n : float or numpy.ndarray
            Tractive effort at the wheel (broadcast against ``v_m_s``) [N].
        """
        v_ax, f_ax = np.asarray(self.speeds_m_s), np.asarray(self.efforts_n)
        tab = np.asarray(self.efficiency)
        v = np.clip(np.asarray(v_m_s, dtype=np.float64), v_ax[0], v_ax[-1])
        f = np.clip(np.asarray(force_n, dtype=np.float64), f_ax[0], f_ax[-1])
        i = np.clip(np.searchsorted(v_ax, v, side="right") - 1, 0, max(v_ax.size - 2, 0))
        j = np.clip(np.searchsorted(f_ax, f, side="right") - 1, 0, max(f_ax.size - 2, 0))
        i1, j1 = np.minimum(i + 1, v_ax.size - 1), np.minimum(j + 1, f_ax.size - 1)
        du = np.where(i1 > i, (v - v_ax[i]) / np.where(i1 > i, v_ax[i1] - v_ax[i], 1.0), 0.0)
        dw = np.where(j1 > j, (f - f_ax[j]) / np.where(j1 > j, f_ax[j1] - f_ax[j], 1.0), 0.0)
        lo = tab[i, j] + dw * (tab[i, j1] - tab[i, j])
        hi = tab[i1, j] + dw * (tab[i1, j1] - tab[i1, j])
        out = lo + du * (hi - lo)
        return float(out) if np.ndim(out) == 0 else out

    @property
    def lowest(self):
        """The lowest efficiency of the map [-]."""
        return min(min(row) for row in self.efficiency)


@dataclass(frozen=True)
class EngineFuelMap:
    """A diesel engine's fuel rate over the power it delivers, and the fuel's heating value.

    Parameters
    ----------
    power_w : sequence of float
        Engine power, strictly increasing from exactly 0 (idling) [W].
    fuel_kg_s : sequence of float
        Fuel rate at those powers, positive and rising with power [kg/s]; the first is the idle fuel
        rate. Beyond the last power the last segment is continued (the Willans line).
    fuel_lhv_j_kg : float
        Lower heating value of the fuel [J/kg] (energy totals of the results).
    """

    power_w: tuple
    fuel_kg_s: tuple
    fuel_lhv_j_kg: float = 42.8e6

    def __post_init__(self):
        p = _axis("engine.power_w", self.power_w, 0.0, 1e8)
        if p[0] != 0.0:
            raise FastrailError(f"engine.power_w must start at 0 W (idling), got engine.power_w[0] = {p[0]:g}")
        if len(p) < 2:
            raise FastrailError("engine.power_w must hold at least two powers (idle and one load), got one")
        try:
            n = len(self.fuel_kg_s)
        except TypeError:
            raise FastrailError(f"engine.fuel_kg_s must be a list of numbers, got {self.fuel_kg_s!r}") from None
        if isinstance(self.fuel_kg_s, (str, bytes)) or n != len(p):
            raise FastrailError(f"engine.fuel_kg_s must hold {len(p)} values (one per engine.power_w), "
                                f"got {self.fuel_kg_s!r}")
        fuel = tuple(val.number(f"engine.fuel_kg_s[{i}]", x, 0.0, 10.0, lo_open=True)
                     for i, x in enumerate(self.fuel_kg_s))
        for i in range(1, n):
            if fuel[i] <= fuel[i - 1]:
                raise FastrailError(f"engine.fuel_kg_s must rise with power, but engine.fuel_kg_s[{i}] = "
                                    f"{fuel[i]:g} follows {fuel[i - 1]:g} kg/s")
        object.__setattr__(self, "power_w", p)
        object.__setattr__(self, "fuel_kg_s", fuel)
        object.__setattr__(self, "fuel_lhv_j_kg",
                           val.number("engine.fuel_lhv_j_kg", self.fuel_lhv_j_kg, 30e6, 60e6))

    @property
    def idle_fuel_kg_s(self):
        """Fuel rate at zero power (idling) [kg/s]."""
        return self.fuel_kg_s[0]

    def fuel_rate_kg_s(self, power_w):
        """Fuel rate [kg/s]: piecewise linear, the idle rate at and below 0, the last segment continued
        beyond the last power.

        Parameters
        ----------
        power_w : float or numpy.ndarray
            Engine power [W].
        """
        p = np.maximum(np.asarray(power_w, dtype=np.float64), 0.0)
        out = np.interp(p, self.power_w, self.fuel_kg_s)
        slope = (self.fuel_kg_s[-1] - self.fuel_kg_s[-2]) / (self.power_w[-1] - self.power_w[-2])
        out = np.where(p > self.power_w[-1], self.fuel_kg_s[-1] + slope * (p - self.power_w[-1]), out)
        return float(out) if np.ndim(out) == 0 else out


def as_record(field_name, value, cls, what):
    """``value`` as a ``cls`` record: one already, or a dict of its fields; else a FastrailError naming
    ``field_name`` (``what`` says what the record holds)."""
    if isinstance(value, dict):
        fields = [f.name for f in dataclasses.fields(cls)]
        unknown = set(value) - set(fields)
        if unknown:
            raise FastrailError(f"{field_name} has no field {sorted(unknown)} (it has {', '.join(fields)})")
        try:
            value = cls(**value)
        except TypeError:
            required = [f.name for f in dataclasses.fields(cls)
                        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
            raise FastrailError(f"{field_name} needs {', '.join(required)}, got {sorted(value)}") from None
    if not isinstance(value, cls):
        raise FastrailError(f"{field_name} must be a fastrail.{cls.__name__} ({what}) or a dict of its fields, got "
                            f"{type(value).__name__}")
    return value
