name: paper_cpu
description: 'Reduced Tr-GO protocol for a 2-core CPU: E0 -> E1, E2, E3, NSGA-II/RM-MEDA/MOPSO,
  Random/PlatData/Tr-GO, 10 seeds; population 50, 25 generations, POP_S 25, 2 s episodes,
  benchmark at generation 5.'
seeds:
- 0
- 1
- 2
- 3
- 4
- 5
- 6
- 7
- 8
- 9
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
- E1
- E2
- E3
algorithms:
- nsga2
- rmmeda
- mopso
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
