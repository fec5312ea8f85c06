name: gpu_smoke
# A smoke test of the mjx path of the sweep (two seeds batched, one-program generations): tiny sizes.
seeds: [0, 1]
backend: mjx
sampling: tripod
simulation:
  episode_s: 1.0
source:
  terrain: E0
  algorithm: same
  pop_size: 64
  generations: 5
  pop_s: 32
targets: [E1]
algorithms: [nsga2]
strategies: [random, platdata, trgo]
pop_size: 64
generations: 5
benchmark_generation: 1
checkpoint_every: 1
hv_ref: {default: [25.0, 10.0]}
transfer:
  solver: nearest
  dim: 8
