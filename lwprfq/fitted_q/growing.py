"""The growing batch: a learner that gathers its own data (Ernst et al. 2005; Riedmiller 2005).

Random episodes cover the states a random policy visits -- on a balancing
task, the first few steps after the start -- and little else; a policy
that balances for a while walks into states the data never saw.  In the
growing batch the learner starts from a few random episodes, then in
rounds runs episodes with its current greedy policy (each action random
with probability ``epsilon``), appends their transitions and fits again on
all of them.  :func:`growing_batch` runs that protocol for any learner with
``fit(transitions)`` and ``greedy_action(states)`` (the Fitted-Q variants,
the trees, NFQ, LSPI) on any gymnasium environment with discrete actions,
and reports after every round what the greedy policy does in fresh episodes.

Each round's learner is built anew by ``build(data)`` and fitted on
everything gathered so far: from scratch (Q_0 = 0, ``refit="scratch"``), or
from the previous round's Q (``refit="warm"``: its first targets bootstrap
from the last Q, for learners whose ``fit`` takes ``q_init``, as
:class:`~lwprfq.fitted_q.iteration.FittedQ` does); a factory that keeps
state between the rounds (NFQ's ``warm_start``) carries its weights over.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field, replace

import numpy as np

from ..utils.validation import as_generator, check_number
from .rollouts import GymEvaluation, evaluate_policy, policy_transitions, random_transitions
from .transitions import Transitions

__all__ = ["GrowingBatch", "growing_batch"]

REFITS = ("scratch", "warm")  #: the ways a round's fit may start (``refit`` of :func:`growing_batch`)


@dataclass
class GrowingBatch:
    """What :func:`growing_batch` gathered and learnt (its example makes one).

    Examples
    --------
    >>> from lwprfq.fitted_q.growing import GrowingBatch
    >>> from lwprfq.fitted_q.rollouts import random_transitions
    >>> run = GrowingBatch(random_transitions("CartPole-v1", 2, seed=0), learner=None,
    ...                    rounds=[{"n_transitions": 40, "success": 0.5}, {"n_transitions": 90, "success": 1.0}])
    >>> run.first_success(), run.first_success(share=0.5)
    (90, 40)
    """

    data: Transitions  #: every transition gathered, the random episodes first, then round by round
    learner: object  #: the last round's fitted learner
    rounds: list = field(default_factory=list)  #: per round, a dict: see :func:`growing_batch`
    #: the fitted learner of :attr:`best_round`: a run can find a policy and lose it at a later refit
    best_learner: object = None
    best_round: int | None = None  #: the round whose evaluation was best (success share, then balancing time)
    #: ``{"last": ..., "best": ...}``: each policy's return, length and success over ``score_episodes`` fresh
    #: episodes (empty unless :func:`growing_batch` was given ``score_episodes``)
    scores: dict = field(default_factory=dict)

    def first_success(self, share: float = 1.0) -> int | None:
        """The transitions gathered before the first policy whose success share reached ``share``, or None."""
        for r in self.rounds:
            if r["success"] >= share:
                return r["n_transitions"]
        return None


def growing_batch(env, build, *, initial_episodes: int = 10, episodes_per_round: int = 10,
                  max_transitions: int = 10_000, max_rounds: int | None = None, epsilon: float = 0.1,
                  min_growth: float = 0.0, refit: str = "scratch",
                  eval_episodes: int = 20, success: str | None = None, max_steps: int | None = None,
                  measure=None, score_episodes: int | None = None, seed=None) -> GrowingBatch:
    """Gather data with the learner's own greedy policy, round after round, and refit.

    Parameters
    ----------
    env : str, EnvSpec, gymnasium.Env or callable
        A gymnasium environment with discrete actions (as for
        :func:`~lwprfq.fitted_q.rollouts.random_transitions`).
    build : callable Transitions -> learner
        Makes the round's (unfitted) learner; it is fitted on all the data.
    initial_episodes : int, default=10
        Random episodes before the first fit.
    episodes_per_round : int, default=10
        Episodes of the current policy gathered after each fit.
    max_transitions : int, default=10000
        Stop after the first fit on at least this many transitions.
    max_rounds : int or None, default=None
        Stop after this many fits as well.
    epsilon : float, default=0.1
        The probability of a random action in the gathered episodes.
    min_growth : float, default=0.0
        A round gathers more of its ``episodes_per_round`` episodes until it
        has added at least this share of the transitions so far: with a
        policy that falls at once a round adds a handful of transitions, and
        the fits, each on all the data, would multiply (0.25 bounds the
        rounds to about 4 ln(budget / initial transitions)).
    refit : {"scratch", "warm"}, default="scratch"
        Each round's fit starts from Q_0 = 0, or from the previous round's
        Q (passed to the learner's ``fit`` as ``q_init``; a learner whose
        ``fit`` takes no ``q_init`` raises TypeError).
    eval_episodes : int, default=20
        Fresh episodes of the greedy policy (no exploration) after each fit.
    success : {"terminated", "survived", None}
        What counts as a success (:func:`~lwprfq.fitted_q.rollouts.evaluate_policy`).
    max_steps : int or None
        Stop each gathered and evaluated episode after this many steps.
    measure : callable (learner, data, visited) -> dict, optional
        More entries for each round's record (the fields of LWPR, say);
        ``visited`` holds the states the evaluation episodes passed through.
    score_episodes : int or None, default=None
        After the last round, score the last and the best round's greedy
        policies on this many fresh episodes each (the same starts for both):
        the field scores a MuJoCo task by the mean return of 100 episodes
        against the environment's ``reward_threshold``.
    seed : int, SeedSequence or Generator
        Round ``r``'s episodes and evaluation are drawn from generators
        derived from this seed and ``r``, so a round can be rerun alone.

    Returns
    -------
    GrowingBatch
        ``rounds[r]`` holds ``round``, ``n_transitions`` (fitted on),
        ``n_episodes``, ``mean_length``, ``success``, ``mean_return`` and
        ``lengths`` of the evaluation, and what ``measure`` returned;
        ``learner`` is the last round's learner, ``best_learner`` the one
        of ``best_round`` (the highest success share, then the longest
        mean balancing time, the earliest of equals), and ``scores`` what
        ``score_episodes`` asked for.

    Examples
    --------
    >>> from lwprfq import FittedQ, LWPRRegressor
    >>> run = growing_batch("CartPole-v1", lambda data: FittedQ(LWPRRegressor(d=1.0), max_iterations=10),
    ...                     initial_episodes=5, episodes_per_round=5, max_rounds=2, eval_episodes=3, seed=0)
    >>> [r["round"] for r in run.rounds], len(run.data) == run.rounds[-1]["n_transitions"]
    ([0, 1], True)
    >>> run.best_round in (0, 1) and run.best_learner is not None
    True
    """
    _check(initial_episodes=initial_episodes, episodes_per_round=episodes_per_round,
           max_transitions=max_transitions, eval_episodes=eval_episodes, max_rounds=max_rounds,
           score_episodes=score_episodes, epsilon=epsilon, min_growth=min_growth, refit=refit)
    base = int(as_generator(seed).integers(2**63))
    data = random_transitions(env, initial_episodes, max_steps, seed=np.random.default_rng([base, 0, 0]))
    n_episodes = initial_episodes
    rounds, learner, best = [], None, (None, None)
    for r in range(max_rounds or np.iinfo(np.int64).max):
        if learner is not None:
            new = []
            while not new or sum(map(len, new)) < min_growth * len(data):
                new.append(policy_transitions(env, learner.greedy_action, episodes_per_round, epsilon=epsilon,
                                              max_steps=max_steps, seed=np.random.default_rng([base, r, 0, len(new)])))
            data = Transitions.concatenate([data, *new])
            n_episodes += episodes_per_round * len(new)
        learner = _fit(build(data), data, refit, learner)
        visited = []

        def policy(states, greedy=learner.greedy_action):
            visited.append(states)
            return greedy(states)

        ev = evaluate_policy(env, policy, eval_episodes, seed=np.random.default_rng([base, r, 1]),
                             max_steps=max_steps, success=success)
        rounds.append({"round": r, "n_transitions": len(data), "n_episodes": n_episodes, **_summary(ev),
                       **(measure(learner, data, np.vstack(visited)) if measure is not None else {})})
        if best[0] is None or _rank(rounds[-1]) > _rank(rounds[best[0]]):
            best = (r, learner)
        if len(data) >= max_transitions:
            break
    scores = {} if score_episodes is None else {
        name: _summary(evaluate_policy(env, fitted.greedy_action, score_episodes, max_steps=max_steps, success=success,
                                       seed=np.random.default_rng([base, 1, 2])))  # one stream for both: same starts
        for name, fitted in (("last", learner), ("best", best[1]))}
    how = (f"growing batch: {initial_episodes} random episodes, then rounds of {episodes_per_round} of the greedy "
           f"policy with epsilon={epsilon} (growing the data by {min_growth:.0%} at least), each fit from "
           f"{'the previous Q' if refit == 'warm' else 'scratch'}")
    data = replace(data, metadata={**data.metadata, "policy": how, "n_trajectories": n_episodes})
    return GrowingBatch(data, learner, rounds, best_learner=best[1], best_round=best[0], scores=scores)


def _rank(record: dict) -> tuple:
    """How a round's evaluation ranks: by success share, then by balancing time (NaN success as none)."""
    share = record["success"]
    return (share if np.isfinite(share) else -1.0, record["mean_length"])


def _check(*, epsilon, min_growth, refit, **counts):
    """Refuse settings :func:`growing_batch` cannot run, naming the one at fault."""
    for name, value in counts.items():
        if value is not None or name not in ("max_rounds", "score_episodes"):
            check_number(value, name, low=1, integer=True)
    check_number(epsilon, "epsilon", low=0.0, high=1.0)
    check_number(min_growth, "min_growth", low=0.0)
    if refit not in REFITS:
        raise ValueError(f"refit must be one of {REFITS}, got {refit!r}")


def _fit(learner, data: Transitions, refit: str, previous):
    """``learner`` fitted on ``data``; with ``refit="warm"``, from the ``previous`` round's Q where there is one."""
    if refit == "scratch":
        return learner.fit(data)
    if "q_init" not in inspect.signature(learner.fit).parameters:
        raise TypeError(f"refit='warm' starts each fit from the previous Q: {type(learner).__name__}.fit takes no "
                        f"q_init (FittedQ does; use refit='scratch' for the others)")
    return learner.fit(data) if previous is None else learner.fit(data, q_init=previous.q_values)


def _summary(ev: GymEvaluation) -> dict:
    return {"mean_length": ev.mean_length, "success": ev.success_fraction, "mean_return": ev.mean_return,
            "lengths": ev.lengths.tolist()}
