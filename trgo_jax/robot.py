"""The hexapod's model (:mod:`trgo_jax.robots.hexapod`) and the arena's heightfield helpers
(:mod:`trgo_jax.robots.arena`) under their short names: ``trgo_jax.robot.build_model(terrain)``."""

from trgo_jax.robots.arena import (CONES, CONTACTS, HFIELD_BASE, HFIELD_OFFSET, HFIELD_Z, PARK_DEPTH,  # noqa: F401
                                   SOLVERS, model_heights, set_slot_heights, terrain_slots)
from trgo_jax.robots.hexapod import (ARMATURE, COXA_LEN, DAMPING, FALL_TILT_DEG, FEMUR_LEN,  # noqa: F401
                                     FOOT_RADIUS, FORCE_LIMIT, FRICTION, HIP_X, KP, LEG_MASS, N_SENSOR,
                                     ROBOT, SENSOR_ACC, SENSOR_POS, SENSOR_QUAT, SENSOR_TOUCH, SENSORS,
                                     START_FOOTPRINT, TIBIA_LEN, TIMESTEP, TORSO_MASS, TORSO_SIZE,
                                     actuator_order_ok, build_model, initial_data, initial_qpos, mjcf,
                                     standing_height, start_ground)
