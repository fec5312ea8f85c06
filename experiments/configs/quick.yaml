# A quick sweep over two terrains, two algorithms and two seeds: a smoke test of the grid,
# sharding and resume at small cost (4 minutes on a shared 2-core CPU with the native backend).
name: quick
seeds: 2
backend: native
simulation:
  episode_s: 1.0
source:
  terrain: E0
  pop_size: 12
  generations: 4
  pop_s: 6
targets: [E1, E2]
algorithms: [nsga2, mopso]
strategies: [random, platdata, trgo]
pop_size: 12
generations: 4
benchmark_generation: 2
checkpoint_every: 2
transfer:
  solver: es
  dim: 3
  solver_options: {population_size: 4, generations: 2}
