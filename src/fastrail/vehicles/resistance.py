"""Running-resistance laws of running-time tools, each reduced to Davis coefficients A + B v + C v^2.

Every law here is quadratic in the speed, so each one gives the equivalent Davis coefficients for
a mass: :meth:`davis` returns ``(A [N], B [N s/m], C [N s^2/m^2])`` with the resistance
``F(v) = A + B v + C v^2`` [N] at speed ``v`` [m/s]. The laws are written as their sources write
them; a wind allowance ``delta_v_air_m_s`` inside a square (Wende's and Sauthoff's air terms,
``((v + dv) / v00)^2``) is expanded into all three coefficients. No law models a real wind: the
allowance is the fixed still-air margin the source gives (15 km/h in TrainRuns.jl), not a weather
input.

* :class:`Davis` -- the quadratic form itself, coefficients in SI.
* :class:`Strahl` -- freight wagons, per weight in permille.
* :class:`Sauthoff` -- passenger coaches, per weight in permille.
* :class:`Wende` -- a traction unit (locomotive or multiple unit), per weight in permille, the
  base resistance split over driving and carrying axles.
* :class:`Composite` -- a sum of laws, each acting on its own mass (a locomotive and its wagons).

Sources: W. J. Davis Jr., "The tractive resistance of electric locomotives and cars", General
Electric Review 29 (1926) 685-708; D. Wende, "Fahrdynamik des Schienenverkehrs", Teubner/Springer
2003 (p. 151 traction units, p. 153 Strahl and Sauthoff), as implemented in TrainRuns.jl
(railtoolkit/TrainRuns.jl, ``src/formulary.jl``: ``tractionUnitResistance``,
``freightWagonsResistance``, ``passengerWagonsResistance``; g = 9.80665 m/s^2,
v00 = 100 km/h, dv_air = 15 km/h in ``src/TrainRuns.jl``).
"""

import dataclasses
from dataclasses import dataclass

from .. import validation as val
from ..errors import FastrailError

G_N_KG = 9.80665  # standard gravity, as TrainRuns.jl uses it [m/s^2]
V00_M_S = 100.0 / 3.6  # Wende's reference speed v00 = 100 km/h [m/s]
DV_AIR_M_S = 15.0 / 3.6  # TrainRuns.jl's still-air allowance dv_air = 15 km/h [m/s]


def _mass(mass_kg):
    return val.number("mass_kg", mass_kg, 0.0, 1e9, lo_open=True)


def _per_weight(mass_kg, k0, k1, k2, dv):
    """Davis coefficients of m g (k0 + k1 v / v00 + k2 ((v + dv) / v00)^2) / 1000, k in permille."""
    w = _mass(mass_kg) * G_N_KG / 1000.0
    return (w * (k0 + k2 * (dv / V00_M_S) ** 2),
            w * (k1 / V00_M_S + 2.0 * k2 * dv / V00_M_S ** 2),
            w * k2 / V00_M_S ** 2)


@dataclass(frozen=True)
class Davis:
    """Davis's quadratic resistance F = A + B v + C v^2 (W. J. Davis Jr., General Electric Review 29,
    1926), coefficients in SI and independent of the mass they are used with.

    Davis fitted his coefficients per axle load, axle count and frontal area in US units (lb per
    short ton, mph); fastrail takes the fitted SI coefficients of one vehicle, as OSRD's
    ``rolling_resistance {type: davis}`` gives them.

    Parameters
    ----------
    a_n : float
        Constant term A [N].
    b_n_s_m : float
        Linear term B [N s/m].
    c_n_s2_m2 : float
        Quadratic term C [N s^2/m^2].
    """

    a_n: float
    b_n_s_m: float
    c_n_s2_m2: float

    def __post_init__(self):
        for name in ("a_n", "b_n_s_m", "c_n_s2_m2"):
            object.__setattr__(self, name, val.number(f"resistance.{name}", getattr(self, name), 0.0, 1e7))

    def davis(self, mass_kg=None):
        """``(A [N], B [N s/m], C [N s^2/m^2])``; the mass is not used.

        Parameters
        ----------
        mass_kg : float, optional
            Ignored (the coefficients are the vehicle's own) [kg].
        """
        return (self.a_n, self.b_n_s_m, self.c_n_s2_m2)


@dataclass(frozen=True)
class Strahl:
    """Strahl's resistance of freight wagons, as Wende (2003, p. 153) gives it and TrainRuns.jl
    implements it (``freightWagonsResistance``): F = m g (f0 + f2 ((v + dv) / v00)^2) / 1000 with
    v00 = 100 km/h, coefficients per weight in permille.

    TrainRuns.jl's Strahl term has no wind allowance (dv = 0, the default); give
    ``delta_v_air_m_s`` where your source adds one.

    Parameters
    ----------
    f0_permille : float
        Base resistance per weight [permille].
    f2_permille : float
        Air resistance per weight at v + dv = v00 [permille].
    delta_v_air_m_s : float
        Still-air allowance dv added to the speed in the air term [m/s].
    """

    f0_permille: float
    f2_permille: float
    delta_v_air_m_s: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "f0_permille", val.number("resistance.f0_permille", self.f0_permille, 0.0, 50.0))
        object.__setattr__(self, "f2_permille", val.number("resistance.f2_permille", self.f2_permille, 0.0, 100.0))
        object.__setattr__(self, "delta_v_air_m_s",
                           val.number("resistance.delta_v_air_m_s", self.delta_v_air_m_s, 0.0, 50.0))

    def davis(self, mass_kg):
        """``(A [N], B [N s/m], C [N s^2/m^2])`` of a consist of ``mass_kg``.

        Parameters
        ----------
        mass_kg : float
            Mass the law acts on [kg].
        """
        return _per_weight(mass_kg, self.f0_permille, 0.0, self.f2_permille, self.delta_v_air_m_s)


@dataclass(frozen=True)
class Sauthoff:
    """Sauthoff's resistance of passenger coaches, as Wende (2003, p. 153) gives it and TrainRuns.jl
    implements it (``passengerWagonsResistance``):
    F = m g (f0 + f1 v / v00 + f2 ((v + dv) / v00)^2) / 1000 with v00 = 100 km/h and the
    still-air allowance dv = 15 km/h, coefficients per weight in permille.

    Parameters
    ----------
    f0_permille : float
        Base resistance per weight [permille].
    f1_permille : float
        Rolling (linear) resistance per weight at v = v00 [permille].
    f2_permille : float
        Air resistance per weight at v + dv = v00 [permille].
    delta_v_air_m_s : float
        Still-air allowance dv added to the speed in the air term [m/s].
    """

    f0_permille: float
    f1_permille: float
    f2_permille: float
    delta_v_air_m_s: float = DV_AIR_M_S

    def __post_init__(self):
        for name, hi in (("f0_permille", 50.0), ("f1_permille", 50.0), ("f2_permille", 100.0),
                         ("delta_v_air_m_s", 50.0)):
            object.__setattr__(self, name, val.number(f"resistance.{name}", getattr(self, name), 0.0, hi))

    def davis(self, mass_kg):
        """``(A [N], B [N s/m], C [N s^2/m^2])`` of coaches of ``mass_kg``.

        Parameters
        ----------
        mass_kg : float
            Mass the law acts on [kg].
        """
        return _per_weight(mass_kg, self.f0_permille, self.f1_permille, self.f2_permille, self.delta_v_air_m_s)


@dataclass(frozen=True)
class Wende:
    """Wende's resistance of a traction unit (Wende 2003, p. 151), as TrainRuns.jl implements it
    (``tractionUnitResistance``):
    F = g (f_td0 m_td + f_tc0 m_tc + f_t2 (m_td + m_tc) ((v + dv) / v00)^2) / 1000 with
    v00 = 100 km/h and dv = 15 km/h; m_td is the mass on the driving axles, m_tc = m - m_td the
    mass on the carrying axles, coefficients per weight in permille.

    These are the railtoolkit rolling-stock fields ``base_resistance`` (f_td0),
    ``rolling_resistance`` (f_tc0) and ``air_resistance`` (f_t2).

    Parameters
    ----------
    base_resistance_permille : float
        Base resistance of the driving axles per weight, f_td0 [permille].
    rolling_resistance_permille : float
        Base resistance of the carrying axles per weight, f_tc0 [permille].
    air_resistance_permille : float
        Air resistance per weight at v + dv = v00, f_t2 [permille].
    traction_mass_share : float
        Share m_td / m of the mass on the driving axles [-].
    delta_v_air_m_s : float
        Still-air allowance dv added to the speed in the air term [m/s].
    """

    base_resistance_permille: float
    rolling_resistance_permille: float
    air_resistance_permille: float
    traction_mass_share: float = 1.0
    delta_v_air_m_s: float = DV_AIR_M_S

    def __post_init__(self):
        for name, lo, hi in (("base_resistance_permille", 0.0, 50.0), ("rolling_resistance_permille", 0.0, 50.0),
                             ("air_resistance_permille", 0.0, 100.0), ("traction_mass_share", 0.0, 1.0),
                             ("delta_v_air_m_s", 0.0, 50.0)):
            object.__setattr__(self, name, val.number(f"resistance.{name}", getattr(self, name), lo, hi))

    def davis(self, mass_kg):
        """``(A [N], B [N s/m], C [N s^2/m^2])`` of a traction unit of ``mass_kg``.

        Parameters
        ----------
        mass_kg : float
            Mass of the traction unit, m_td + m_tc [kg].
        """
        share = self.traction_mass_share
        base = share * self.base_resistance_permille + (1.0 - share) * self.rolling_resistance_permille
        return _per_weight(mass_kg, base, 0.0, self.air_resistance_permille, self.delta_v_air_m_s)


LAWS = (Davis, Strahl, Sauthoff, Wende)


@dataclass(frozen=True)
class Composite:
    """A sum of resistance laws, each acting on its own mass: a traction unit and its wagons.

    Parameters
    ----------
    parts : sequence of (law, float)
        ``(law, mass_kg)`` pairs: a :class:`Davis`, :class:`Strahl`, :class:`Sauthoff` or
        :class:`Wende` law and the mass it acts on [-, kg].
    """

    parts: tuple

    def __post_init__(self):
        try:
            items = list(self.parts)
        except TypeError:
            raise FastrailError("resistance.parts must be a list of (law, mass_kg) pairs") from None
        if not items:
            raise FastrailError("resistance.parts must hold at least one (law, mass_kg) pair, got none")
        out = []
        for i, p in enumerate(items):
            try:
                law, mass = p
            except (TypeError, ValueError):
                raise FastrailError(f"resistance.parts[{i}] must be a (law, mass_kg) pair, got {p!r}") from None
            if not isinstance(law, LAWS):
                raise FastrailError(f"resistance.parts[{i}] must be a Davis, Strahl, Sauthoff or Wende law, "
                                    f"got {type(law).__name__}")
            out.append((law, val.number(f"resistance.parts[{i}].mass_kg", mass, 0.0, 1e9, lo_open=True)))
        object.__setattr__(self, "parts", tuple(out))

    def davis(self, mass_kg=None):
        """``(A [N], B [N s/m], C [N s^2/m^2])``: the sum of the parts at their own masses.

        Parameters
        ----------
        mass_kg : float, optional
            Ignored (each part carries its mass) [kg].
        """
        a = b = c = 0.0
        for law, mass in self.parts:
            da, db, dc = law.davis(mass)
            a, b, c = a + da, b + db, c + dc
        return (a, b, c)


def is_law(obj):
    return isinstance(obj, LAWS + (Composite,))


def law_from_dict(d):
    """The law whose fields ``d`` holds (``dataclasses.asdict`` of a law, e.g. from a result's vehicle
    JSON): the class is the one whose field names are exactly ``d``'s keys.

    Parameters
    ----------
    d : dict
        Field names and values; a :class:`Composite`'s ``parts`` as ``[[law dict, mass_kg], ...]``.
    """
    if not isinstance(d, dict):
        raise FastrailError(f"resistance must be a mapping of a law's fields, got {d!r}")
    if set(d) == {"parts"}:
        return Composite(tuple((law_from_dict(law), mass) for law, mass in d["parts"]))
    for cls in LAWS:
        names = set(cls.__dataclass_fields__)
        required = {n for n, f in cls.__dataclass_fields__.items() if f.default is dataclasses.MISSING}
        if required <= set(d) <= names:
            return cls(**d)
    raise FastrailError(f"resistance: no law has the fields {sorted(d)}")


def force_n(law, mass_kg, v_m_s):
    """Resistance of ``law`` on ``mass_kg`` at speed ``v_m_s`` [N] (scalar or array).

    Parameters
    ----------
    law : Davis, Strahl, Sauthoff, Wende or Composite
        The resistance law.
    mass_kg : float
        Mass the law acts on [kg].
    v_m_s : float or numpy.ndarray
        Speed [m/s].
    """
    a, b, c = law.davis(mass_kg)
    return a + b * v_m_s + c * v_m_s * v_m_s


__all__ = ["Composite", "Davis", "Sauthoff", "Strahl", "Wende", "force_n", "law_from_dict"]
