%YAML 1.2
---
# A made-up regional train in the railtoolkit rolling-stock schema 2022.05 (as TrainRuns.jl reads it):
# one locomotive and three passenger coaches. Values are illustrative, not a real vehicle's.
schema: https://railtoolkit.org/schema/rolling-stock.json
schema_version: "2022.05"
trains:
  - name: Example regional train
    id: example-re
    formation: [loco, coach, coach, coach]

vehicles:
  - name: Example electric locomotive
    id: loco
    vehicle_type: traction unit
    power_type: electric
    length: 19.0          # m
    mass: 84.0            # t
    mass_traction: 84.0   # t on the driven axles
    speed_limit: 160      # km/h
    a_braking: -0.45      # m/s^2
    rotation_mass: 1.09   # -
    base_resistance: 2.5  # permille (driving axles)
    air_resistance: 1.2   # permille at 100 km/h (with 15 km/h still-air allowance)
    tractive_effort:      # [km/h, N]
      - [0.0, 250000]
      - [40.0, 250000]
      - [80.0, 140000]
      - [120.0, 93000]
      - [160.0, 70000]

  - name: Example coach
    id: coach
    vehicle_type: passenger
    length: 26.4          # m
    mass: 45.0            # t
    load_limit: 6.0       # t
    speed_limit: 200      # km/h
    rotation_mass: 1.04   # -
    base_resistance: 1.0  # permille
    rolling_resistance: 0.2  # permille at 100 km/h
    air_resistance: 0.8   # permille at 100 km/h (with 15 km/h still-air allowance)
