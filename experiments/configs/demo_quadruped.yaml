# The built-in demo (demo.yaml) with the quadruped of trgo_jax/robots/quadruped.py instead of the
# hexapod: the same study code runs any registered robot.
extends: demo
name: demo_quadruped
robot: quadruped
sampling: template
description: >-
  The demo study with a 4-legged robot (trgo_jax/robots/quadruped.py): source NSGA-II on flat
  ground E0, POP_S transferred to the hills E1, Random vs PlatData vs Tr-GO initial populations.
