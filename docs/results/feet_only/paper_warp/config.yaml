name: paper_warp
description: 'Full Tr-GO protocol on MuJoCo Warp (paper Section IV): source on E0
  (population 200, 100 generations, POP_S = best 100), targets E1-E3 x NSGA-II/RM-MEDA/MOPSO
  x Random/PlatData/Tr-GO, population 200, 100 generations, 5 seeds, 5 s episodes.'
seeds:
- 0
- 1
- 2
- 3
- 4
backend: mjx
sampling: tripod
simulation:
  episode_s: 5.0
  impl: warp
source:
  terrain: E0
  algorithm: same
  pop_size: 200
  generations: 100
  pop_s: 100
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
pop_size: 200
generations: 100
benchmark_generation: 10
checkpoint_every: 5
hv_ref:
  default:
  - 25.0
  - 10.0
algorithm_params: {}
transfer:
  solver: es
