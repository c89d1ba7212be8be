"""dgcrl_ref: the reference implementation of Demonstration-Guided Continual RL (DGCRL).

Importing the package registers its Gymnasium environments (``dgcrl_ref/NavigationV1-v0`` ...).
"""
from dgcrl_ref import envs as _envs  # noqa: F401  (registers the environments)

__version__ = "0.1.0"
