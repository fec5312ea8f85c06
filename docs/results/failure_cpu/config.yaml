name: failure_cpu
description: 'Reduced failure study for a 2-core CPU (paper Tables IV-V): NSGA-II,
  Random/PlatData/Tr-GO, 3 seeds, on E1/E3 hills with 6, 8, 11 octaves and E2 rocks
  of height 0.6, 0.8, 1.0; population 50, 25 generations, POP_S 25, 2 s episodes.'
seeds:
- 0
- 1
- 2
backend: native
sampling: tripod
robot: hexapod
simulation:
  episode_s: 2.0
source:
  terrain: E0
  algorithm: same
  pop_size: 50
  generations: 25
  pop_s: 25
targets:
- E1_oct6
- E1_oct8
- E1_oct11
- E3_oct6
- E3_oct8
- E3_oct11
- E2_h0.6
- E2_h0.8
- E2_h1.0
algorithms:
- nsga2
strategies:
- random
- platdata
- trgo
pop_size: 50
generations: 25
benchmark_generation: 5
checkpoint_every: 5
hv_ref:
  default:
  - 25.0
  - 10.0
algorithm_params: {}
transfer:
  solver: es
  dim: 10
  solver_options:
    population_size: 4
    generations: 5
