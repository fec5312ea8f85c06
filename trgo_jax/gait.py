"""The hexapod's 54-parameter sinusoidal gait (:mod:`trgo_jax.robots.hexapod`) under its short
name: ``decode``, ``encode``, ``targets``, ``tripod``, ``standing``, ``sample`` and the joint
layout. Other robots' gaits are their :class:`~trgo_jax.robots.Robot` records' ``targets`` and
``sample``."""

from trgo_jax.robots.hexapod import (AMP_MAX, GAIT, INITIAL_POSTURE, JOINT_HI, JOINT_LO,  # noqa: F401
                                     JOINT_RANGE_DEG, N_JOINTS, N_LEGS, N_PARAMS, SAMPLE_MODES, TRIPOD_A,
                                     TRIPOD_B, decode, encode, sample, standing, targets, tripod)
