"""From a line and a vehicle to optimised subsections and journeys: input checks, runs, searches,
time allocation and hybrid energy management. The public entry points are in :mod:`.api`."""
