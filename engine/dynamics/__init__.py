"""The dynamic model Ψ_Dyn: motions simulated in batched MuJoCo rollouts, falls, χ, prefixes."""

from engine.dynamics.dynamic_model import DynamicModel
from engine.dynamics.prefix import Nominal
from engine.dynamics.rollout import Rollout, poses_from_pq
from engine.dynamics.scoring import Evaluation, evaluate_rollout, simulate_norm
from engine.dynamics.sim_settings import FallCriteria, SimSettings
from engine.dynamics.simulate import record_nominal, simulate

__all__ = [
    "DynamicModel",
    "Evaluation",
    "FallCriteria",
    "Nominal",
    "Rollout",
    "SimSettings",
    "evaluate_rollout",
    "poses_from_pq",
    "record_nominal",
    "simulate",
    "simulate_norm",
]
