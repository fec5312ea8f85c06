# The paper's protocol (Section IV), with 10 seeds instead of one run per condition (the tests
# pair seeds: with 5, the smallest attainable p is 0.0625).
# Source: NSGA-II / RM-MEDA / MOPSO on flat ground E0, population 200, 100 generations from a
# random population, POP_S = the best 100 by non-dominated sorting (each target algorithm uses
# the source evolved by the same algorithm). Targets: E1, E2, E3 x 3 algorithms x 3 strategies,
# population 200, 100 generations. Table III benchmark: Tr-GO's mean objectives at generation 10.
# Meant for a GPU: python -m experiments.sweep --config paper --backend mjx
name: paper
description: >-
  Full Tr-GO protocol (paper Section IV): source on E0 (population 200, 100 generations,
  POP_S = best 100), targets E1-E3 x NSGA-II/RM-MEDA/MOPSO x Random/PlatData/Tr-GO,
  population 200, 100 generations, 10 seeds, 5 s episodes.
seeds: 10
backend: auto
sampling: tripod
simulation:
  episode_s: 5.0
source:
  terrain: E0
  algorithm: same
  pop_size: 200
  generations: 100
  pop_s: 100
targets: [E1, E2, E3]
algorithms: [nsga2, rmmeda, mopso]
strategies: [random, platdata, trgo]
pop_size: 200
generations: 100
benchmark_generation: 10
checkpoint_every: 5
hv_ref: {default: [25.0, 10.0]}
transfer:
  solver: es          # evosax Sep-CMA-ES per POP_S gait; every simulation is charged to Tr-GO
