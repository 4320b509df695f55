"""What a robot's force levels allow: the controller that knows the model, at candidate action sets (notebook 08).

Before a learner is blamed for failing to balance a robot with a set of
force levels, :class:`~lwprfq.envs.lqr.LQRPolicy` (an LQR law from the
model linearised about the upright, each force rounded to the nearest level:
the greedy action of the model's own value function) is run on each
candidate set, from :data:`EPISODES` starts of gymnasium's reset, for the
environment's 1000 steps.  A set at which it balances every start allows
balancing; one at which it falls bounds only what one-step greedy control
can do with it.  The robots' levels of the growing batch on the double
pendulum are chosen from this measurement.
"""

from __future__ import annotations

import numpy as np

from .robots import LEVELS, ROBOTS
from .runner import Group, Prefix, experiment

#: the actuators' ranges: InvertedPendulum-v5 [-3, 3], InvertedDoublePendulum-v5 [-1, 1]
FORCE_BOUND = {"pendulum": 3.0, "double_pendulum": 1.0}
#: the candidate action sets, by name: the force itself ("continuous"), k evenly spaced levels over the actuator's
#: range ("3" to "9"; "3" is the robots' LEVELS), and five uneven ones, finer near zero
ACTION_SETS = ("continuous", "3", "5", "7", "9", "uneven5")
#: [choice] the uneven set, as shares of the bound
UNEVEN = (-1.0, -0.25, 0.0, 0.25, 1.0)
#: [choice] starts per action set: gymnasium's thresholds are a mean return over 100 episodes
EPISODES = 100
#: gymnasium's reward thresholds (the environments' specs): a mean return over 100 episodes that "solves" the task
REWARD_THRESHOLD = {"pendulum": 950.0, "double_pendulum": 9100.0}
#: [choice, measured by controllability] the double pendulum's force levels for its growing batch: the fewest evenly
#: spaced levels at which the reference controller balances every one of its 100 starts (at the robots' LEVELS, three,
#: it balances 6)
SECOND_ROBOT_SET = "5"
#: the target of issue 47, fixed before any learner's record at those levels (2026-12-22): the online LWPR variant
#: (the one that balanced the first robot) balances every one of the 20 evaluation episodes for the 1000 steps in more
#: than half of its runs within this many transitions, and is scored as the field scores it too (a mean return over 100
#: episodes against REWARD_THRESHOLD)
SECOND_ROBOT_TARGET = {"method": "online", "transitions": 25_000, "share_of_runs": 0.5}


def action_set(robot: str, name: str):
    """The force levels of ``name`` (one of :data:`ACTION_SETS`) on ``robot``, or None for the force itself.

    Examples
    --------
    >>> action_set("double_pendulum", "5"), action_set("pendulum", "uneven5")
    ((-1.0, -0.5, 0.0, 0.5, 1.0), (-3.0, -0.75, 0.0, 0.75, 3.0))
    """
    if name not in ACTION_SETS:
        raise ValueError(f"unknown action set {name!r}; choose from {ACTION_SETS}")
    bound = FORCE_BOUND[robot]
    if name == "continuous":
        return None
    if name == "uneven5":
        return tuple(float(bound * v) for v in UNEVEN)
    return tuple(float(v) for v in np.linspace(-bound, bound, int(name)))


#: [choice] the LQR law's costs: Q = STATE_COST I over qpos and qvel, R = ACTION_COST
STATE_COST, ACTION_COST = 1.0, 1.0


def controllability_protocol() -> dict:
    return {"envs": ROBOTS, "episodes": EPISODES, "bounds": FORCE_BOUND, "uneven": UNEVEN, "state_cost": STATE_COST,
            "action_cost": ACTION_COST, "robots_levels": LEVELS}


def run_controllability(setting: dict, rng: np.random.Generator, steps: int | None = None) -> dict:
    """The reference controller on one robot at one action set: each start's balancing time and return.

    With ``steps``, the first ``steps`` episodes only (the quick tier's
    check by prefix, :data:`EPISODES_PREFIX`).
    """
    from ..envs.lqr import LQRPolicy, run_episodes

    robot = setting["robot"]
    policy = LQRPolicy(ROBOTS[robot], action_set(robot, setting["levels"]), state_cost=STATE_COST,
                       action_cost=ACTION_COST)
    seeds = rng.integers(0, 2**31 - 1, EPISODES)
    lengths, returns = run_episodes(policy, seeds[:steps])
    return {"lengths": lengths.tolist(), "returns": returns.tolist(), "gains": policy.K_[0].tolist()}


def episode_weights(result: dict) -> list:
    """An episode's share of a run's cost: its length."""
    return result["lengths"]


def first_episodes(result: dict, steps: int) -> dict:
    """What the first ``steps`` episodes determine: their lengths and returns, and the gains."""
    return {"lengths": result["lengths"][:steps], "returns": result["returns"][:steps], "gains": result["gains"]}


#: the quick tier checks a run by its first episodes
EPISODES_PREFIX = Prefix(episode_weights, first_episodes, min_steps=2, unit="episodes")


@experiment
def controllability(robots=tuple(ROBOTS), sets=ACTION_SETS):
    """The reference controller on every robot at every candidate action set (one run each: it draws only the
    starts)."""
    settings = tuple({"robot": robot, "levels": name} for robot in robots for name in sets)
    return [Group("controllability", run_controllability, settings, 1, protocol=controllability_protocol(),
                  kinds=("robot", "levels"), prefix=EPISODES_PREFIX)]
