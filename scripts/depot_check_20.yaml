# 20 random starts in the largest area of nav2's depot SLAM map at 0.5 m cells
# (numpy default_rng(1)), budget 1.5 x the reachable cells: the check of docs/benchmark.md
# section 1b, 'Regret rounds in ccpp-train-scale'. Not a benchmark figure.
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b0
  start:
  - 7
  - 42
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b1
  start:
  - 18
  - 19
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b2
  start:
  - 1
  - 42
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b3
  start:
  - 8
  - 26
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b4
  start:
  - 4
  - 45
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b5
  start:
  - 22
  - 12
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b6
  start:
  - 13
  - 38
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b7
  start:
  - 28
  - 26
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b8
  start:
  - 3
  - 11
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b9
  start:
  - 12
  - 28
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b10
  start:
  - 28
  - 25
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b11
  start:
  - 14
  - 39
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b12
  start:
  - 26
  - 25
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b13
  start:
  - 24
  - 49
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b14
  start:
  - 1
  - 52
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b15
  start:
  - 25
  - 7
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b16
  start:
  - 9
  - 30
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b17
  start:
  - 12
  - 8
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b18
  start:
  - 7
  - 59
- budget: 2251
  map: ../../shared/data/maps/nav2/depot.yaml
  name: depot-b19
  start:
  - 15
  - 55
