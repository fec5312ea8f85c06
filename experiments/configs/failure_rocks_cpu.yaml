# The rock half of the reduced failure study (failure_cpu.yaml) with the study's 5 s episodes, so
# that the target point (0.1 m/s x 5 s = 0.5 m ahead) lies beyond the rock-free disc at the start
# (0.4 m): with failure_cpu's 2 s episodes it lies at 0.2 m, inside it, and rocks cannot block the
# way. NSGA-II on E2-style rocks of height 0.8 and 1.0, Random/PlatData/Tr-GO, 3 seeds;
# population 50, 25 generations, POP_S 25. About 25 minutes on a 2-core CPU.
extends: failure_cpu
name: failure_rocks_cpu
description: >-
  Reduced failure study on rocks for a 2-core CPU with 5 s episodes: NSGA-II, Random/PlatData/Tr-GO,
  3 seeds, E2 rocks of height 0.8 and 1.0; population 50, 25 generations, POP_S 25.
simulation:
  episode_s: 5.0
targets: [E2_h0.8, E2_h1.0]
