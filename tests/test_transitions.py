"""Transitions: validation, generation, and storage."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lwprfq import MountainCar, Transitions, load_transitions, random_trajectories


def small():
    return Transitions(
        states=[[0.0, 1.0], [1.0, 2.0], [2.0, 3.0]],
        actions=[0, 2, 1],
        rewards=[0.0, 0.5, 1.0],
        next_states=[[1.0, 2.0], [2.0, 3.0], [3.0, 4.0]],
        terminal=[False, False, True],
        n_actions=3,
    )


def test_fields_are_typed_and_read_only():
    T = small()
    assert T.states.dtype == np.float64 and T.actions.dtype == np.int64 and T.terminal.dtype == bool
    assert len(T) == 3 and T.state_dim == 2 and T.n_actions == 3
    with pytest.raises(ValueError):
        T.rewards[0] = 1.0


@pytest.mark.parametrize(
    "change, message",
    [
        ({"states": [[0.0, np.nan], [1.0, 2.0], [2.0, 3.0]]}, "states: row 0 is not finite"),
        ({"next_states": [[1.0, 2.0], [2.0, np.inf], [3.0, 4.0]]}, "next_states: row 1"),
        ({"rewards": [0.0, 0.5]}, "rewards has 2 rows, but states has 3"),
        ({"actions": [0, 3, 1]}, "actions: row 1 holds action 3, outside \\[0, 3\\)"),
        ({"actions": [0, -1, 1]}, "row 1 holds action -1"),
        ({"actions": [0.0, 1.5, 1.0]}, "row 1 holds 1.5, not an integer"),
        ({"terminal": [0, 2, 1]}, "terminal: row 1 holds 2"),
        ({"next_states": [[1.0], [2.0], [3.0]]}, "next_states has shape"),
        ({"states": [0.0, 1.0, 2.0]}, "states must be 2-D"),
        ({"rewards": ["a", "b", "c"]}, "rewards must be numeric"),
    ],
)
def test_malformed_data_is_rejected_with_the_field_and_row(change, message):
    base = {f: getattr(small(), f) for f in ("states", "actions", "rewards", "next_states", "terminal")}
    base.update(change)
    with pytest.raises(ValueError, match=message):
        Transitions(**base, n_actions=3)


def test_npz_round_trip_is_exact(tmp_path):
    T = random_trajectories(MountainCar(), 5, 50, rng=42)
    assert T.metadata["seed"] == 42
    path = T.save(tmp_path / "car")
    assert path.suffix == ".npz" and path.with_suffix(".json").exists()
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["environment"] == "MountainCar()" and meta["n_transitions"] == len(T) and "lwprfq_version" in meta
    back = load_transitions(path)
    assert back == T and back.metadata == T.metadata
    assert not list(tmp_path.glob("*.tmp"))


def test_csv_loading(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text(
        "action,state_0,state_1,reward,next_state_0,next_state_1,terminal\n"
        "1,0.0,1.0,0.0,1.0,2.0,0\n"
        "0,1.0,2.0,1.0,2.0,3.0,true\n"
    )
    T = load_transitions(path, n_actions=2)
    assert T.states.tolist() == [[0.0, 1.0], [1.0, 2.0]]
    assert T.actions.tolist() == [1, 0] and T.terminal.tolist() == [False, True]


def test_csv_errors_name_the_line(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("state_0,action,reward,next_state_0,terminal\n0.0,1,x,1.0,0\n")
    with pytest.raises(ValueError, match="line 2: cannot read column 'reward'"):
        load_transitions(path)
    path.write_text("state_0,reward,next_state_0,terminal\n0.0,1.0,1.0,0\n")
    with pytest.raises(ValueError, match="missing \\['action'\\]"):
        load_transitions(path)


def test_random_trajectories_are_ordered_and_reproducible():
    env = MountainCar()
    a = random_trajectories(env, 20, 30, rng=np.random.default_rng(1))
    b = random_trajectories(env, 20, 30, rng=np.random.default_rng(1))
    assert a == b
    # trajectories follow each other, each in time order: s' of one row is s of the next
    cont = np.all(a.next_states[:-1] == a.states[1:], axis=1)
    breaks = np.flatnonzero(~cont)
    assert len(breaks) == 19  # 20 trajectories
    lengths = np.diff(np.concatenate([[-1], breaks, [len(a) - 1]]))
    ends = np.concatenate([breaks, [len(a) - 1]])
    assert np.all((lengths == 30) | a.terminal[ends])
    assert not a.terminal[:-1][cont].any()


def test_subsets_and_concatenation():
    T = small()
    assert T[T.actions == 2].actions.tolist() == [2]
    assert len(Transitions.concatenate([T, T])) == 6
