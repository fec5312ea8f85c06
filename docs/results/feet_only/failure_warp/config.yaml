name: failure_warp
description: 'Failure study (paper Tables IV-V) on MuJoCo Warp: NSGA-II, Random/PlatData/Tr-GO,
  on E1/E3 hills with 6, 8, 11 octaves and E2 rocks of height 0.6, 0.8, 1.0; population
  200, 100 generations, 5 seeds.'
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
pop_size: 200
generations: 100
benchmark_generation: 10
checkpoint_every: 5
hv_ref:
  default:
  - 25.0
  - 10.0
algorithm_params: {}
transfer: {}
