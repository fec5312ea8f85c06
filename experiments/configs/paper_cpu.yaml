# A documented reduction of the paper's protocol (paper.yaml) that fits a 2-core CPU in about
# two hours with the native backend and whole-body contact: the three target terrains, the three
# algorithms, all three strategies, 10 seeds (the tests pair seeds: with 5 the smallest
# attainable p is 0.0625); populations 200 -> 50, generations
# 100 -> 25, POP_S 100 -> 25 (the same half of the source population), episodes 5 s -> 2 s, Table III's benchmark at
# generation 5 (the paper's 10 of 100 would be 2.5 of 25: too early to be more than noise),
# TCA latent dimension 20 -> 10, Tr-GIGP's ES inner solver 4 x 5 = 20 simulations per POP_S
# gait (the transfer default is 8 x 10), all charged to Tr-GO.
name: paper_cpu
description: >-
  Reduced Tr-GO protocol for a 2-core CPU: E0 -> E1, E2, E3, NSGA-II/RM-MEDA/MOPSO, Random/PlatData/Tr-GO, 10 seeds;
  population 50, 25 generations, POP_S 25, 2 s episodes, benchmark at generation 5.
seeds: 10
backend: native
sampling: tripod
simulation:
  episode_s: 2.0
source:
  terrain: E0
  algorithm: same
  pop_size: 50
  generations: 25
  pop_s: 25
targets: [E1, E2, E3]
algorithms: [nsga2, rmmeda, mopso]
strategies: [random, platdata, trgo]
pop_size: 50
generations: 25
benchmark_generation: 5
checkpoint_every: 5
hv_ref: {default: [25.0, 10.0]}
transfer:
  solver: es
  dim: 10
  solver_options: {population_size: 4, generations: 5}
