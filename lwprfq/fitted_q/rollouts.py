"""Episodes of any gymnasium environment: data for Fitted-Q, and a policy's return, length and success.

A general gymnasium environment cannot be put in an arbitrary state, so it
cannot offer the batch dynamics ``step_batch`` that the paper's criteria
use.  :func:`random_transitions` and :func:`evaluate_policy` therefore run
episodes through the environment's own ``reset``/``step``: the first gives
the :class:`~lwprfq.fitted_q.transitions.Transitions` that ``FittedQ`` learns from,
the second the return, length and success of a policy such as
``FittedQ.greedy_action``.  Only ``terminated`` marks a transition terminal
(its value is not bootstrapped); an episode cut by a time limit
(``truncated``) ends the trajectory with a non-terminal transition.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium
import numpy as np

from ..envs.gym import check_spaces
from ..utils.validation import as_generator, check_number
from .transitions import Transitions

__all__ = ["GymEvaluation", "evaluate_policy", "policy_transitions", "random_transitions"]


def _make(env):
    """A (factory, single env) pair from an id, a factory or an instance."""
    if isinstance(env, (str, gymnasium.envs.registration.EnvSpec)):
        return (lambda: gymnasium.make(env)), gymnasium.make(env)
    if isinstance(env, gymnasium.Env):
        factory = (lambda: gymnasium.make(env.spec)) if env.spec is not None else None
        return factory, env
    if callable(env):
        return env, env()
    raise ValueError(f"expected a gymnasium environment, its id or a factory, got {type(env).__name__}")


def _episode_seeds(seed, n: int) -> np.ndarray:
    """One reset seed per episode, drawn from ``seed`` (an int, SeedSequence or Generator)."""
    return as_generator(seed).integers(0, 2**31 - 1 - n, 1)[0] + np.arange(n)


def random_transitions(env, n_trajectories: int, max_steps: int | None = None, seed=None) -> Transitions:
    """Transitions of ``n_trajectories`` episodes of the uniform random policy.

    Parameters
    ----------
    env : str, EnvSpec, gymnasium.Env or callable
        The environment, its registered id, or a function that makes it.
    n_trajectories : int
    max_steps : int, default=None
        Stop each episode after this many steps (in addition to the
        environment's own time limit, which marks the last step truncated).
    seed : int, SeedSequence or Generator, default=None
        Fixes every episode: episode ``i`` is reset with seed ``base + i``
        and its actions are drawn from a generator derived from ``seed``.

    Returns
    -------
    Transitions
        Episodes one after another, each in time order; ``terminal`` is the
        environment's ``terminated`` flag.

    Examples
    --------
    >>> T = random_transitions("CartPole-v1", 3, seed=0)
    >>> T.n_actions, T.state_dim, int(T.terminal.sum())
    (2, 4, 3)
    """
    return policy_transitions(env, None, n_trajectories, max_steps=max_steps, seed=seed)


def policy_transitions(env, policy, n_episodes: int, *, epsilon: float = 0.0, max_steps: int | None = None,
                       seed=None) -> Transitions:
    """Transitions of ``n_episodes`` episodes of ``policy``, each action random with probability ``epsilon``.

    ``policy`` maps an (n, state_dim) array of observations to n action
    indices (``FittedQ.greedy_action``), here called with one row per step;
    None is the uniform random policy (:func:`random_transitions`).  The
    other arguments and the result are :func:`random_transitions`'.  Per
    step, a draw from the seed's generator decides exploration (none when
    ``epsilon`` is 0) and a second picks the random action.

    Examples
    --------
    >>> T = policy_transitions("CartPole-v1", lambda obs: (obs[:, 2] > 0).astype(int), 2, epsilon=0.1, seed=0)
    >>> T.metadata["policy"], len(T) > 2 * 9
    ('given, epsilon=0.1', True)
    """
    n_episodes = check_number(n_episodes, "n_episodes", low=1, integer=True)
    check_number(epsilon, "epsilon", low=0.0, high=1.0)
    if max_steps is not None:
        max_steps = check_number(max_steps, "max_steps", low=1, integer=True)
    _, env = _make(env)
    state_dim, n_actions, start = check_spaces(env)
    rng = as_generator(seed)
    rows = []
    for episode_seed in _episode_seeds(rng, n_episodes):
        obs, _ = env.reset(seed=int(episode_seed))
        for t in range(max_steps or np.iinfo(np.int64).max):
            a = _next_action(policy, obs, epsilon, n_actions, rng)
            nxt, r, term, trunc, _ = env.step(start + a)
            rows.append((obs, a, r, nxt, term))
            obs = nxt
            if term or trunc:
                break
    S, A, R, S2, T = (np.array(col) for col in zip(*rows))
    meta = {"environment": str(env.spec.id if env.spec else env), "n_trajectories": n_episodes,
            "max_steps": max_steps, "policy": "uniform random" if policy is None else f"given, epsilon={epsilon}",
            "source": "gymnasium"}
    return Transitions(S.reshape(-1, state_dim), A, R, S2.reshape(-1, state_dim), T, n_actions=n_actions,
                       metadata=meta)


def _next_action(policy, obs, epsilon: float, n_actions: int, rng: np.random.Generator) -> int:
    """The policy's action at ``obs``, or a uniform random one (always, without a policy)."""
    if policy is None or (epsilon > 0.0 and rng.random() < epsilon):
        return int(rng.integers(n_actions))
    return int(_actions(policy, np.asarray(obs, dtype=np.float64)[None, :], n_actions)[0])


@dataclass(frozen=True)
class GymEvaluation:
    """What a policy did in ``len(returns)`` episodes of a gymnasium environment (what :func:`evaluate_policy`
    returns).

    Examples
    --------
    >>> from lwprfq.fitted_q.rollouts import evaluate_policy
    >>> ev = evaluate_policy("CartPole-v1", lambda obs: (obs[:, 2] > 0).astype(int), n_episodes=4, seed=0,
    ...                      success="survived")
    >>> type(ev).__name__, ev.returns.shape, bool(ev.mean_return == ev.mean_length)    # CartPole pays 1 a step
    ('GymEvaluation', (4,), True)
    """

    mean_return: float  #: undiscounted return, averaged over episodes
    mean_length: float  #: steps per episode
    success_fraction: float  #: NaN where no success is defined
    returns: np.ndarray
    lengths: np.ndarray
    successes: np.ndarray  #: bool per episode (all False where undefined)
    #: what counted as a success: "terminated", "survived", "is_success" (the environment's info), or "none"
    #: (no rule given nor known: pass ``success=``)
    success_rule: str = "none"


def evaluate_policy(env, policy, n_episodes: int = 100, seed=None, max_steps: int | None = None,
                    success: str | None = None) -> GymEvaluation:
    """Run ``policy`` for ``n_episodes`` episodes and report return, length and success.

    The episodes run side by side in a ``gymnasium.vector.SyncVectorEnv``
    when ``env`` can be made again (an id, a factory, or an instance with a
    spec), so that ``policy`` sees all running states as one batch: an
    LWPR prediction of n rows costs far less than n predictions of one
    row.  Otherwise they run one after another on the instance.  Both ways
    episode ``i`` is reset with seed ``base + i``, so they give the same result.

    Parameters
    ----------
    policy : callable
        Maps an (n, state_dim) array of observations to n action indices
        (0-based, as ``FittedQ.greedy_action`` returns them).
    success : {"terminated", "survived", None}, default=None
        What counts as a success: the episode terminated (a goal reached,
        as in Acrobot or MountainCar), or it ran to the time limit without
        terminating (balancing).  Defaults to the environment's
        ``success_on`` attribute if it has one (our environments do), else
        to ``info["is_success"]`` at the episode's end if the environment
        reports it, else no success is defined: ``success_fraction`` is then
        NaN and ``success_rule`` says "none".  For an environment that ends
        an episode by truncation when the task is survived (CartPole, a
        balancing robot), give ``"survived"``; for one that terminates when a
        goal is reached (MountainCar, Acrobot), ``"terminated"``.

    The policy must return integer action indices, 0-based and below the
    number of actions; anything else is refused with a ValueError naming it.

    Examples
    --------
    CartPole balanced by pushing towards the side the pole leans to, over 10 episodes:

    >>> import numpy as np
    >>> from lwprfq.fitted_q.rollouts import evaluate_policy
    >>> lean = lambda obs: (obs[:, 2] + 0.5 * obs[:, 3] > 0).astype(int)
    >>> ev = evaluate_policy("CartPole-v1", lean, n_episodes=10, seed=0, success="survived")
    >>> ev.lengths.shape, ev.success_rule, bool(ev.mean_length > 100)
    ((10,), 'survived', True)
    """
    n_episodes = check_number(n_episodes, "n_episodes", low=1, integer=True)
    if success not in (None, "terminated", "survived"):
        raise ValueError(f"success must be 'terminated', 'survived' or None, got {success!r}")
    factory, single = _make(env)
    check_spaces(single)
    success = success or getattr(single.unwrapped, "success_on", None)
    seeds = _episode_seeds(seed, n_episodes)
    if factory is not None and n_episodes > 1:
        vec = gymnasium.vector.SyncVectorEnv([factory] * n_episodes)
        out = _run_batch(vec, policy, seeds, max_steps)
        vec.close()
    else:
        out = [_run_batch(_OneEnv(single), policy, [s], max_steps) for s in seeds]
        out = tuple(np.concatenate(parts) for parts in zip(*out))
    returns, lengths, terminated, info_success = out
    ok, rule = _successes(success, terminated, info_success)
    fraction = float(ok.mean()) if rule != "none" else float("nan")
    return GymEvaluation(float(returns.mean()), float(lengths.mean()), fraction, returns, lengths, ok, rule)


def _successes(success, terminated, info_success) -> tuple[np.ndarray, str]:
    """Each episode's success by the rule given or known, and the rule's name ("none" where there is none)."""
    if success == "terminated":
        return terminated, "terminated"
    if success == "survived":
        return ~terminated, "survived"
    if info_success is not None and np.isfinite(info_success).all():
        return info_success.astype(bool), "is_success"
    return np.zeros(terminated.shape, bool), "none"


def _actions(policy, obs, n_actions: int) -> np.ndarray:
    """``policy(obs)`` as action indices, refused with a ValueError naming the first that is not one."""
    raw = np.asarray(policy(obs))
    if raw.shape != (obs.shape[0],):
        raise ValueError(f"the policy returned shape {raw.shape} for {obs.shape[0]} observations; "
                         f"it must return one action index per row")
    if raw.dtype.kind not in "iub":
        floats = raw.dtype.kind == "f"
        wrong = ~np.isfinite(raw) | (raw != np.round(raw)) if floats else np.ones(raw.shape, bool)
        if wrong.any():  # a float that is a whole number is taken, as Transitions takes it
            bad = raw[np.flatnonzero(wrong)[0]].item()
            raise ValueError(f"the policy returned {bad!r} ({raw.dtype}); it must return integer action "
                             f"indices 0..{n_actions - 1} (FittedQ.greedy_action does)")
    actions = raw.astype(np.int64)
    outside = np.flatnonzero((actions < 0) | (actions >= n_actions))
    if outside.size:
        raise ValueError(f"the policy returned action {actions[outside[0]]}, outside 0..{n_actions - 1}: "
                         f"the environment has {n_actions} actions, indexed from 0 whatever its space's start")
    return actions


class _OneEnv:
    """One environment behind the few vector-env calls :func:`_run_batch` makes."""

    def __init__(self, env):
        self.env, self.num_envs = env, 1
        self.single_action_space = env.action_space

    def reset(self, seed):
        obs, info = self.env.reset(seed=int(seed[0]))
        return obs[None, :], info

    def step(self, actions):
        obs, r, term, trunc, info = self.env.step(actions[0])
        if "is_success" in info:
            info = {"is_success": np.array([info["is_success"]]), "_is_success": np.array([True])}
        return obs[None, :], np.array([r]), np.array([term]), np.array([trunc]), info


def _run_batch(vec, policy, seeds, max_steps):
    """Run every sub-environment for one episode; (returns, lengths, terminated, is_success)."""
    n = vec.num_envs
    start, n_actions = int(vec.single_action_space.start), int(vec.single_action_space.n)
    obs, _ = vec.reset(seed=[int(s) for s in seeds])
    returns, lengths = np.zeros(n), np.zeros(n, dtype=np.int64)
    terminated, running = np.zeros(n, bool), np.ones(n, bool)
    info_success = np.full(n, np.nan)
    while running.any() and (max_steps is None or lengths.max() < max_steps):
        actions = np.zeros(n, dtype=np.int64)
        actions[running] = _actions(policy, np.asarray(obs, dtype=np.float64)[running], n_actions)
        obs, r, term, trunc, info = vec.step(actions + start)
        returns[running] += r[running]
        lengths[running] += 1
        if "is_success" in info:
            got = running & info.get("_is_success", np.ones(n, bool))
            info_success[got] = np.asarray(info["is_success"], float)[got]
        terminated |= running & term
        running &= ~(term | trunc)
    return returns, lengths, terminated, info_success
