name: failure_rocks_cpu
description: 'Reduced failure study on rocks for a 2-core CPU with 5 s episodes: NSGA-II,
  Random/PlatData/Tr-GO, 3 seeds, E2 rocks of height 0.8 and 1.0; population 50, 25
  generations, POP_S 25.'
seeds:
- 0
- 1
- 2
backend: native
sampling: tripod
robot: hexapod
simulation:
  episode_s: 5.0
source:
  terrain: E0
  algorithm: same
  pop_size: 50
  generations: 25
  pop_s: 25
targets:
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
