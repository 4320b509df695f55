"""Gymnasium: the paper's problems as gymnasium environments, and the spaces Fitted-Q accepts.

Needs gymnasium, a dependency of lwprfq.  Importing this
module registers

- ``lwprfq/MountainCar-v0``: the paper's mountain car (2000 steps, the
  evaluation horizon of section V.C);
- ``lwprfq/InvertedPendulum-v0``: the LSPI pendulum (3000 steps);
- ``lwprfq/NoisyPendulum-v0``: the pendulum crossed with ``k`` noise
  problems (``gymnasium.make("lwprfq/NoisyPendulum-v0", k=4)``; Table II).

``gymnasium.make("lwprfq.envs.gym:lwprfq/MountainCar-v0")`` imports the module
and makes the environment in one call.

:func:`check_spaces` says whether Fitted-Q can learn on a gymnasium
environment; :mod:`lwprfq.fitted_q.rollouts` runs its episodes.
"""

from __future__ import annotations

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError('lwprfq.envs.gym needs gymnasium: pip install gymnasium (a dependency of lwprfq)') from exc

from ..utils.validation import check_number
from . import Environment, InvertedPendulum, MountainCar, pendulum_with_noise

__all__ = [
    "InvertedPendulumEnv",
    "MountainCarEnv",
    "NoisyPendulumEnv",
    "PaperEnv",
    "check_spaces",
]


# --- our problems as gymnasium environments ---------------------------------


class PaperEnv(gymnasium.Env):
    """A problem of the paper (an :class:`~lwprfq.envs.Environment`) as a gymnasium.Env.

    The dynamics are the problem's own ``step_batch`` on one state, with the
    environment's ``np_random`` as the only source of randomness, so that
    ``reset(seed=s)`` fixes the episode.  ``reset(options={"state": s})``
    starts from ``s``.  ``success_on`` says what counts as a success:
    ``"terminated"`` (reaching a goal) or ``"survived"`` (not terminating
    before the time limit); :func:`~lwprfq.fitted_q.rollouts.evaluate_policy` reads it.

    Examples
    --------
    >>> from lwprfq import MountainCar
    >>> from lwprfq.envs.gym import PaperEnv
    >>> env = PaperEnv(MountainCar())
    >>> obs, info = env.reset(seed=0, options={"state": [-0.5, 0.0]})
    >>> obs.tolist(), env.action_space
    ([-0.5, 0.0], Discrete(3))
    """

    metadata = {"render_modes": []}
    success_on = "terminated"

    def __init__(self, problem: Environment, render_mode: str | None = None):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported: these environments do not render")
        self.problem = problem
        low, high = self._bounds(problem)
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self.action_space = spaces.Discrete(problem.n_actions)
        self.state: np.ndarray | None = None

    @staticmethod
    def _bounds(problem):
        return np.asarray(problem.observation_low, float), np.asarray(problem.observation_high, float)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if options and "state" in options:
            state = np.asarray(options["state"], dtype=np.float64).reshape(self.problem.state_dim)
        else:
            state = self.problem.sample_starts(1, self.np_random)[0]
        self.state = np.array(state, dtype=np.float64)
        return self.state.copy(), {}

    def step(self, action):
        if self.state is None:
            raise RuntimeError("call reset() before step()")
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        nxt, reward, term = self.problem.step_batch(self.state[None, :], np.array([int(action)]), self.np_random)
        self.state = nxt[0].copy()
        return self.state.copy(), float(reward[0]), bool(term[0]), False, {}


class MountainCarEnv(PaperEnv):
    """The paper's mountain car; success is reaching the goal.

    Examples
    --------
    >>> import gymnasium
    >>> import lwprfq.envs.gym    # registers lwprfq/MountainCar-v0 and the pendulums
    >>> env = gymnasium.make("lwprfq/MountainCar-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, env.action_space, env.spec.max_episode_steps
    ((2,), Discrete(3), 2000)
    """

    def __init__(self, render_mode=None):
        super().__init__(MountainCar(), render_mode)


class InvertedPendulumEnv(PaperEnv):
    """The LSPI pendulum; success is not falling before the time limit.

    The angle is unbounded in the observation space: the step that falls
    ends beyond pi/2.

    Examples
    --------
    Pushing one way only, the pole falls within a few seconds (terminated):

    >>> from lwprfq.envs.gym import InvertedPendulumEnv
    >>> env = InvertedPendulumEnv()
    >>> obs, info = env.reset(seed=0)
    >>> steps, terminated = 0, False
    >>> while not terminated:
    ...     obs, reward, terminated, truncated, info = env.step(2)
    ...     steps += 1
    >>> bool(abs(obs[0]) > 1.57), steps < 100, reward
    (True, True, -1.0)
    """

    success_on = "survived"

    def __init__(self, render_mode=None):
        super().__init__(InvertedPendulum(), render_mode)

    @staticmethod
    def _bounds(problem):
        low, high = PaperEnv._bounds(problem)
        low[0], high[0] = -np.inf, np.inf
        return low, high


class NoisyPendulumEnv(InvertedPendulumEnv):
    """The pendulum crossed with ``k`` noise problems (Table II).

    Examples
    --------
    >>> from lwprfq.envs.gym import NoisyPendulumEnv
    >>> env = NoisyPendulumEnv(k=2)
    >>> env.observation_space.shape, env.action_space    # 3 x 1 x 1 actions: only the pendulum's count
    ((4,), Discrete(3))
    """

    def __init__(self, k: int = 1, render_mode=None):
        k = check_number(k, "k", low=0, integer=True)
        PaperEnv.__init__(self, pendulum_with_noise(k), render_mode)
        self.k = k


def _register() -> None:
    specs = (("MountainCar-v0", "MountainCarEnv", 2000),
             ("InvertedPendulum-v0", "InvertedPendulumEnv", 3000),
             ("NoisyPendulum-v0", "NoisyPendulumEnv", 3000))
    for name, cls, steps in specs:
        env_id = f"lwprfq/{name}"
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=f"lwprfq.envs.gym:{cls}", max_episode_steps=steps)


_register()


# --- what Fitted-Q accepts of any gymnasium environment -----------------------


def check_spaces(env) -> tuple[int, int, int]:
    """(state_dim, n_actions, first action) of ``env``, or a ValueError saying why not.

    Fitted-Q with LWPR regresses Q on a flat vector of continuous inputs,
    one regressor per discrete action, so the observation space must be a
    1-D ``Box`` and the action space a ``Discrete``.

    Examples
    --------
    >>> import gymnasium
    >>> from lwprfq.envs.gym import check_spaces
    >>> check_spaces(gymnasium.make("CartPole-v1"))
    (4, 2, 0)
    >>> check_spaces(gymnasium.make("Pendulum-v1"))
    Traceback (most recent call last):
    ...
    ValueError: action space Box(-2.0, 2.0, (1,), float32) is not Discrete: ...
    """
    obs, act = env.observation_space, env.action_space
    if isinstance(obs, spaces.Discrete):
        raise ValueError(f"observation space {obs} is a finite set of states, not continuous inputs: "
                         "gymnasium.wrappers.FlattenObservation turns it into one-hot inputs LWPR can take "
                         "(or, for a small table, Fitted-Q with lwprfq.Tabular learns it exactly)")
    if not isinstance(obs, spaces.Box):
        raise ValueError(f"observation space {obs} is not a Box: LWPR needs continuous inputs "
                         "(wrap a Dict/Tuple space with gymnasium.wrappers.FlattenObservation)")
    if len(obs.shape) != 1:
        raise ValueError(f"observation space has shape {obs.shape}; LWPR needs a flat vector "
                         "(use gymnasium.wrappers.FlattenObservation)")
    if not isinstance(act, spaces.Discrete):
        raise ValueError(f"action space {act} is not Discrete: Fitted-Q here learns one regressor per "
                         "action, so continuous actions must be discretised first "
                         "(lwprfq.envs.wrappers.DiscreteActions for chosen levels of a 1-D force, or "
                         "gymnasium.wrappers.DiscretizeAction)")
    return int(obs.shape[0]), int(act.n), int(act.start)
