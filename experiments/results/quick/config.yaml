name: quick
description: ''
seeds:
- 0
- 1
backend: native
sampling: tripod
robot: hexapod
simulation:
  episode_s: 1.0
source:
  terrain: E0
  algorithm: same
  pop_size: 12
  generations: 4
  pop_s: 6
targets:
- E1
- E2
algorithms:
- nsga2
- mopso
strategies:
- random
- platdata
- trgo
pop_size: 12
generations: 4
benchmark_generation: 2
checkpoint_every: 2
hv_ref:
  default:
  - 25.0
  - 10.0
algorithm_params: {}
transfer:
  solver: es
  dim: 3
  solver_options:
    population_size: 4
    generations: 2
