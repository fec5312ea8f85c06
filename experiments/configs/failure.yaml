# The failure study (paper Section IV.C, Tables IV and V): NSGA-II on terrains much further from
# flat ground: Perlin hills with 6, 8 and 11 octaves (E1 and E3 style) and rocks of height 0.6,
# 0.8 and 1.0 (E2 style). Otherwise the paper's protocol. The report's "Final populations"
# table is the Tables IV-V analogue (-1 where no individual walks forward without falling).
name: failure
description: >-
  Failure study (paper Tables IV-V): NSGA-II, Random/PlatData/Tr-GO, on E1/E3 hills with 6, 8, 11
  octaves and E2 rocks of height 0.6, 0.8, 1.0; population 200, 100 generations, 10 seeds.
seeds: 10
backend: auto
simulation:
  episode_s: 5.0
source:
  terrain: E0
  pop_size: 200
  generations: 100
  pop_s: 100
targets: [E1_oct6, E1_oct8, E1_oct11, E3_oct6, E3_oct8, E3_oct11, E2_h0.6, E2_h0.8, E2_h1.0]
algorithms: [nsga2]
strategies: [random, platdata, trgo]
pop_size: 200
generations: 100
benchmark_generation: 10
checkpoint_every: 5
