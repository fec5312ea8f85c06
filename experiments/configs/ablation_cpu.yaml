# The ablation of ablation.yaml reduced like paper_cpu.yaml to fit a 2-core CPU with the native
# backend: every initial-population strategy on E1 with NSGA-II, 15 seeds; population 50,
# 25 generations, POP_S 25, 2 s episodes, benchmark at generation 5, TCA dimension 10, Tr-GIGP's
# ES inner solver 4 x 5 simulations per POP_S gait. Simulations per initial population at these
# sizes: random, platdata, mutation 50; trgo_surrogate 50; trgo_lean 250; trgo_nearest 250;
# trgo, trgo_identity and best_of_k 525. About 40 minutes.
extends: paper_cpu
name: ablation_cpu
description: >-
  Reduced ablation of the initial population for a 2-core CPU: E1, NSGA-II, all nine strategies,
  15 seeds; population 50, 25 generations, POP_S 25, 2 s episodes, benchmark at generation 5.
seeds: 15
targets: [E1]
algorithms: [nsga2]
strategies: [random, platdata, trgo, mutation, best_of_k, trgo_lean, trgo_surrogate, trgo_nearest, trgo_identity]
