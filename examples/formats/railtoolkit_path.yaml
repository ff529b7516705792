%YAML 1.2
---
# A made-up 6 km running path in the railtoolkit running-path schema 2022.05 (as TrainRuns.jl reads it).
schema: https://railtoolkit.org/schema/running-path.json
schema_version: "2022.05"
paths:
  - name: Example path
    id: example-path
    characteristic_sections:
      # [ position m, speed limit km/h, path resistance permille ]
      - [    0.0, 100,  0.0 ]
      - [ 1500.0, 120,  4.0 ]
      - [ 3000.0,  80, -2.5 ]
      - [ 4200.0, 120,  0.0 ]
      - [ 6000.0, 120,  0.0 ]
    points_of_interest:
      # [ position m, label, front or rear ]
      - [ 2800.0, halt, front ]
      - [ 6000.0, terminus, front ]
