# Built-in demo: `python -m experiments.sweep` with no arguments loads this file.
# E0 -> E1 with NSGA-II and all three initial-population strategies, one seed, small sizes:
# a few minutes on a 2-core laptop CPU with the native (C MuJoCo) backend.
name: demo
description: >-
  Demo of the Tr-GO study at toy size: source NSGA-II on flat ground E0, POP_S transferred to the
  Perlin hills E1, Random vs PlatData vs Tr-GO initial populations. The numbers show the pipeline
  works, not what Tr-GO achieves (see docs/results/ for larger runs).
seeds: [0]
backend: native
sampling: tripod
simulation:
  episode_s: 2.0
source:
  terrain: E0
  algorithm: same
  pop_size: 24
  generations: 8
  pop_s: 12
targets: [E1]
algorithms: [nsga2]
strategies: [random, platdata, trgo]
pop_size: 24
generations: 8
benchmark_generation: 3
checkpoint_every: 2
hv_ref: {default: [25.0, 10.0]}
transfer:
  solver: es
  dim: 4                 # TCA latent dimension (paper: 20, with POP_S = 100)
  solver_options: {population_size: 4, generations: 3}   # 12 simulations per POP_S gait, all charged to Tr-GO
