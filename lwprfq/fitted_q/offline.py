"""Logged data in the offline-RL community's format: Minari, the Farama Foundation's successor to D4RL.

:func:`load_minari` reads a Minari dataset (a ``MinariDataset``, a local
dataset id, or a dataset's folder) into :class:`~lwprfq.fitted_q.transitions.Transitions`;
:func:`save_minari` writes transitions as a Minari dataset others can load
with ``minari.load_dataset``.  A Minari episode holds T + 1 observations and
T actions, rewards, terminations and truncations: its step t is the
transition (obs[t], action[t], reward[t], obs[t + 1]), terminal where
``terminations[t]`` (a truncated episode ends on a non-terminal one).

Fitted-Q here learns one regressor per discrete action, so a dataset of
continuous actions (a 1-D ``Box``, as MuJoCo's) is read through the levels of
:class:`~lwprfq.envs.wrappers.DiscreteActions`: each action must lie on one
of them (or, with ``snap=True``, is moved to the nearest and a warning says
how many were and how far).  Needs ``pip install "lwprfq[minari]"`` (minari
with its HDF5 backend); nothing is downloaded: a dataset id is looked up in
minari's local folder (``MINARI_DATASETS_PATH``, default ``~/.minari/datasets``).
Writing uses ``minari.create_dataset_from_buffers``, which needs no jax.
"""

from __future__ import annotations

import os
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .transitions import Transitions

__all__ = ["episodes_of", "load_minari", "save_minari"]


def require_minari():
    """The minari package, or an ImportError saying how to install it."""
    try:
        import minari
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError('reading and writing Minari datasets needs minari: pip install "lwprfq[minari]"') from exc
    return minari


def load_minari(dataset, levels=None, snap: bool = False) -> Transitions:
    """The transitions of every episode of a Minari dataset, one episode after another.

    Parameters
    ----------
    dataset : minari.MinariDataset, str or Path
        The dataset, its id in minari's local folder, or the folder of a dataset (the one holding ``data/``).
    levels : sequence of float, default=None
        For a dataset of 1-D continuous actions: the force of each discrete action (as given to
        :class:`~lwprfq.envs.wrappers.DiscreteActions`); an action becomes the index of its level.
    snap : bool, default=False
        Move an action that lies on no level to the nearest one (a warning counts them) instead of refusing it.

    Examples
    --------
    >>> import tempfile
    >>> from lwprfq.fitted_q.offline import load_minari, save_minari
    >>> from lwprfq.fitted_q.rollouts import random_transitions
    >>> data = random_transitions("CartPole-v1", 3, seed=0)
    >>> folder = save_minari(data, "cartpole/random-v0", root=tempfile.mkdtemp(), env="CartPole-v1")
    >>> load_minari(folder)
    Transitions(56 transitions, 4 inputs, 2 actions, 3 terminal; CartPole-v1, uniform random, minari cartpole/random-v0)
    """
    ds = _dataset(dataset)
    obs_space, act_space = ds.observation_space, ds.action_space
    if len(getattr(obs_space, "shape", ()) or ()) != 1:
        raise ValueError(f"the dataset's observation space {obs_space} is not a flat vector; LWPR needs one")
    episodes = list(ds.iterate_episodes())
    if not episodes:
        raise ValueError(f"the dataset {ds.spec.dataset_id} holds no episode")
    S, A, R, S2, T = (np.concatenate(part) for part in zip(*(_episode(ep) for ep in episodes)))
    actions, n_actions = _action_indices(A, act_space, levels, snap)
    meta = {"environment": _env_id(ds), "policy": ds.storage.metadata.get("algorithm_name", "unknown"),
            "source": f"minari {ds.spec.dataset_id}", "n_episodes": len(episodes)}
    if levels is not None:
        meta["levels"] = [float(v) for v in levels]
    return Transitions(S, actions, R, S2, T, n_actions=n_actions, metadata=meta)


def _dataset(dataset):
    minari = require_minari()
    if isinstance(dataset, minari.MinariDataset):
        return dataset
    path = Path(dataset)
    if path.is_dir():
        return minari.MinariDataset(path / "data" if (path / "data").is_dir() else path)
    return minari.load_dataset(str(dataset))


def _episode(ep) -> tuple:
    obs = np.asarray(ep.observations, dtype=np.float64)
    obs = obs.reshape(obs.shape[0], -1)
    return obs[:-1], np.asarray(ep.actions), np.asarray(ep.rewards, dtype=np.float64), obs[1:], \
        np.asarray(ep.terminations, dtype=bool)


def _action_indices(A: np.ndarray, space, levels, snap: bool) -> tuple[np.ndarray, int]:
    """The dataset's actions as 0-based indices, and how many actions there are."""
    n = getattr(space, "n", None)
    if n is not None:  # Discrete, perhaps with a start
        return A.astype(np.int64).reshape(-1) - int(space.start), int(n)
    if levels is None:
        raise ValueError(f"the dataset's actions are continuous ({space}); give the levels of each discrete "
                         f"action (levels=[-3.0, 0.0, 3.0], as lwprfq.envs.wrappers.DiscreteActions takes them)")
    lv = np.asarray(levels, dtype=np.float64)
    a = np.asarray(A, dtype=np.float64)
    if a.ndim > 1 and a.shape[1:] != (1,):
        raise ValueError(f"levels map a 1-D action; the dataset's actions have shape {a.shape[1:]}")
    a = a.reshape(-1)
    dist = np.abs(a[:, None] - lv[None, :])
    nearest = dist.argmin(axis=1)
    moved = dist[np.arange(a.size), nearest] > 1e-6 * np.maximum(1.0, np.abs(lv[nearest]))
    if moved.any() and not snap:
        i = int(np.flatnonzero(moved)[0])
        raise ValueError(f"{int(moved.sum())} of {a.size} actions lie on none of the levels {lv.tolist()} (the first, "
                         f"row {i}: {a[i]!r}); pass snap=True to take the nearest level")
    if moved.any():
        warnings.warn(f"{int(moved.sum())} of {a.size} actions were moved to the nearest of the levels {lv.tolist()}, "
                      f"by at most {float(dist[moved, nearest[moved]].max()):.4g}", UserWarning, stacklevel=3)
    return nearest.astype(np.int64), int(lv.size)


def _env_id(ds) -> str:
    spec = ds.spec.env_spec
    return spec.id if spec is not None else ds.spec.dataset_id


def episodes_of(transitions: Transitions) -> list[slice]:
    """The episodes of ``transitions``: a new one after a terminal step or where s' is not the next row's s.

    Examples
    --------
    >>> from lwprfq import Transitions
    >>> from lwprfq.fitted_q.offline import episodes_of
    >>> T = Transitions([[0.0], [1.0], [5.0]], [0, 0, 0], [0.0, 0.0, 0.0], [[1.0], [2.0], [6.0]], [False, False, True])
    >>> episodes_of(T)    # row 2 does not start where row 1 ended
    [slice(0, 2, None), slice(2, 3, None)]
    """
    T = transitions
    if len(T) == 0:
        return []
    breaks = T.terminal[:-1] | np.any(T.next_states[:-1] != T.states[1:], axis=1)
    ends = np.flatnonzero(breaks) + 1
    edges = np.concatenate([[0], ends, [len(T)]])
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def save_minari(transitions: Transitions, dataset_id: str, root=None, env=None, levels=None, *,
                algorithm_name: str | None = None, author: str = "lwprfq", author_email: str = "lwprfq@localhost",
                code_permalink: str | None = None, description: str | None = None) -> Path:
    """Write ``transitions`` as the Minari dataset ``dataset_id``; returns its folder.

    Episodes are cut where a step is terminal or its s' is not the next row's s; an episode that does not end
    on a terminal step is written as truncated.  ``root`` is minari's datasets folder (default its own).
    ``env`` (an id or spec) gives the spaces and lets users recreate the environment; without it the
    observations are an unbounded float64 ``Box`` and the actions a ``Discrete``, or with ``levels`` a 1-D
    ``Box`` of the levels' forces.  Minari's own names for the rest (author, ...) are passed through.

    Examples
    --------
    Random CartPole episodes written as a dataset, and opened with minari's own class (with ``root`` as
    ``MINARI_DATASETS_PATH``, ``minari.load_dataset("cartpole/random-v0")`` finds it too):

    >>> import tempfile
    >>> import minari
    >>> from lwprfq.fitted_q.offline import save_minari
    >>> from lwprfq.fitted_q.rollouts import random_transitions
    >>> folder = save_minari(random_transitions("CartPole-v1", 4, seed=1), "cartpole/random-v0",
    ...                      root=tempfile.mkdtemp(), env="CartPole-v1")
    >>> folder.parent.name, folder.name
    ('cartpole', 'random-v0')
    >>> minari.MinariDataset(folder / "data").total_episodes
    4
    """
    minari = require_minari()
    import gymnasium
    from minari.data_collector import EpisodeBuffer

    if not isinstance(transitions, Transitions) or len(transitions) == 0:
        raise ValueError("save_minari writes a non-empty Transitions")
    T = transitions
    lv = None if levels is None else np.asarray(levels, dtype=np.float64)
    if lv is not None and lv.size != T.n_actions:
        raise ValueError(f"{lv.size} levels for {T.n_actions} actions")
    buffers = []
    for k, ep in enumerate(episodes_of(T)):
        obs = np.vstack([T.states[ep], T.next_states[ep][-1:]])
        actions = T.actions[ep] if lv is None else lv[T.actions[ep]][:, None]
        terminal = T.terminal[ep]
        buffers.append(EpisodeBuffer(id=k, observations=obs, actions=actions, rewards=list(T.rewards[ep]),
                                     terminations=list(terminal),
                                     truncations=[False] * (len(terminal) - 1) + [not bool(terminal[-1])]))
    spaces = {}
    if env is None:
        spaces["observation_space"] = gymnasium.spaces.Box(-np.inf, np.inf, (T.state_dim,), np.float64)
        spaces["action_space"] = (gymnasium.spaces.Discrete(T.n_actions) if lv is None else
                                  gymnasium.spaces.Box(float(lv.min()), float(lv.max()), (1,), np.float64))
    with _datasets_root(root), warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # minari's advice on description and eval_env
        ds = minari.create_dataset_from_buffers(
            dataset_id, buffers, env=env, algorithm_name=algorithm_name or str(T.metadata.get("policy", "unknown")),
            author=author, author_email=author_email, code_permalink=code_permalink,
            description=description or f"lwprfq Transitions: {T!r}", **spaces)
        return Path(ds.spec.data_path).parent


@contextmanager
def _datasets_root(root):
    """Minari's datasets folder set to ``root`` (its ``MINARI_DATASETS_PATH``) for the block, if given."""
    if root is None:
        yield
        return
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old
