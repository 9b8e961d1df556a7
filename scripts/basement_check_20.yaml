# 20 random starts in the largest area of the real basement SLAM map at 0.5 m cells
# (numpy default_rng(1)), budget 1.5 x the reachable cells, drawn like
# scripts/depot_check_20.yaml: a check of the basement family with more games than its
# two benchmark scenarios (docs/benchmark.md). Not a benchmark figure.
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b0
  start:
  - 30
  - 33
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b1
  start:
  - 40
  - 9
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b2
  start:
  - 22
  - 31
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b3
  start:
  - 31
  - 25
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b4
  start:
  - 26
  - 23
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b5
  start:
  - 42
  - 45
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b6
  start:
  - 36
  - 1
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b7
  start:
  - 48
  - 25
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b8
  start:
  - 24
  - 26
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b9
  start:
  - 35
  - 9
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b10
  start:
  - 48
  - 22
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b11
  start:
  - 36
  - 43
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b12
  start:
  - 46
  - 28
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b13
  start:
  - 44
  - 50
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b14
  start:
  - 22
  - 38
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b15
  start:
  - 45
  - 23
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b16
  start:
  - 32
  - 27
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b17
  start:
  - 34
  - 40
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b18
  start:
  - 30
  - 41
- budget: 1266
  map: ../../shared/data/maps/basement/basement.yaml
  name: basement-b19
  start:
  - 38
  - 12
