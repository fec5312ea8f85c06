name: demo
description: 'Demo of the Tr-GO study at toy size: source NSGA-II on flat ground E0,
  POP_S transferred to the Perlin hills E1, Random vs PlatData vs Tr-GO initial populations.
  The numbers show the pipeline works, not what Tr-GO achieves (see docs/results/
  for larger runs).'
seeds:
- 0
backend: native
sampling: tripod
robot: hexapod
simulation:
  episode_s: 2.0
source:
  terrain: E0
  algorithm: same
  pop_size: 24
  generations: 8
  pop_s: 12
targets:
- E1
algorithms:
- nsga2
strategies:
- random
- platdata
- trgo
pop_size: 24
generations: 8
benchmark_generation: 3
checkpoint_every: 2
hv_ref:
  default:
  - 25.0
  - 10.0
algorithm_params: {}
transfer:
  solver: es
  dim: 4
  solver_options:
    population_size: 4
    generations: 3
