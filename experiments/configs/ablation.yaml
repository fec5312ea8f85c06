# Does transfer pay, at matched budgets? Every initial-population strategy on E1 with NSGA-II,
# from the paper's source runs (E0, population 200, 100 generations, POP_S = best 100), at the
# paper's sizes, 15 seeds. docs/transfer.md gives each strategy's simulations at these sizes:
# random, platdata, mutation and trgo_surrogate 200; trgo_lean and trgo_nearest 1,000; trgo,
# trgo_identity and best_of_k 8,100 (best_of_k spends trgo's budget on random samples).
# Meant for a GPU: trgo sweep --config ablation --backend mjx
extends: paper
name: ablation
description: >-
  Ablation of the initial population on E1 with NSGA-II at matched budgets: Random, PlatData,
  POP_S + mutation, best-of-k random at Tr-GO's budget, Tr-GO with es (8,100 simulations) and lean
  (1,000), with the surrogate and nearest inner solvers, and with the identity map instead of TCA;
  population 200, 100 generations, 15 seeds, 5 s episodes.
seeds: 15
targets: [E1]
algorithms: [nsga2]
strategies: [random, platdata, trgo, mutation, best_of_k, trgo_lean, trgo_surrogate, trgo_nearest, trgo_identity]
