"""What every vehicle kind provides to the solvers, so that callers ask the vehicle instead of
checking its class.

A kind is a frozen dataclass with a ``kind`` name, ``name``, ``mass_kg``, ``n_units`` and a
``replace(**changes)`` method, plus the members of :class:`VehicleKind` (defaults here; a kind
overrides what differs).
"""

from typing import Protocol, runtime_checkable


@runtime_checkable
class Vehicle(Protocol):
    """The interface the solvers rely on (see :class:`VehicleKind` for the meaning of each member)."""

    kind: str
    name: str
    mass_kg: float
    n_units: int
    cost_is_energy: bool
    is_electric: bool
    runs_on_battery: bool

    @property
    def hybrid_active(self) -> bool: ...

    @property
    def has_battery(self) -> bool: ...

    @property
    def can_optimise_braking(self) -> bool: ...

    def planning_vehicle(self): ...

    def timing_vehicle(self): ...

    def fastest_vehicle(self): ...

    def on_line(self, top_speed_m_s): ...

    def replace(self, **changes): ...


class VehicleKind:
    """Defaults of the :class:`Vehicle` members (a diesel without a battery)."""

    # a run's cost is energy [J] (simple, electric, battery-electric, tractive-effort), else fuel [kg]
    # (hydro-mechanic, hybrid, diesel-electric, diesel-tractive-effort): the optimiser minimises it
    cost_is_energy = False
    # electric traction on the simple kernel family (electric, diesel-electric, battery-electric)
    is_electric = False
    # the battery is the only source (battery-electric): the SOC is carried through the journey and
    # its dwell, and charged at every terminus
    runs_on_battery = False

    @property
    def hybrid_active(self):
        """True for a parallel hybrid with its M/G enabled (x and the SOC balance apply)."""
        return False

    @property
    def has_battery(self):
        """True where runs carry a state of charge (an active hybrid, a battery-electric)."""
        return False

    @property
    def can_optimise_braking(self):
        """True where a gentler brake can pay (the M/G or the electric brake recuperates): the
        braking-force factor q may be searched."""
        return False

    def planning_vehicle(self):
        """The vehicle the searches run on (a battery-electric plans as its electric twin: same
        trajectory, the battery only changes the cost)."""
        return self

    def timing_vehicle(self):
        """The vehicle whose time-optimal runs set the running times (a hybrid's diesel, as in the
        paper)."""
        return self.planning_vehicle()

    def fastest_vehicle(self):
        """The vehicle of the time-optimal run (a hybrid runs it purely diesel-driven, as in the
        paper)."""
        return self

    def on_line(self, top_speed_m_s):
        """The vehicle as it runs on a line whose highest speed limit is ``top_speed_m_s`` [m/s] (an
        all-electric brake is judged at the speeds it will run); most kinds are unchanged.

        Parameters
        ----------
        top_speed_m_s : float
            The line's highest speed limit [m/s].
        """
        return self
