"""A planar two-link arm: forward kinematics, its Jacobian, and resolved-rate control of the hand.

Notebook 00 learns the arm's forward kinematics with LWPR from random
joint angles and steers the hand with the learnt Jacobian
(:meth:`lwprfq.LWPR.predict_jacobian`): the use a robotics lab makes of
LWPR's derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..utils.validation import as_float_array, check_number

__all__ = ["Tracking", "TwoLinkArm", "resolved_rate"]


@dataclass(frozen=True)
class TwoLinkArm:
    """Two links in a plane, joint angles ``q = (q1, q2)`` (rad), the hand at the tip of the second link.

    ``hand(q) = (l1 cos q1 + l2 cos(q1 + q2), l1 sin q1 + l2 sin(q1 + q2))``.

    Parameters
    ----------
    upper : float, default=1.0
        Length of the first link (m).
    fore : float, default=0.8
        Length of the second link (m).

    Examples
    --------
    >>> arm = TwoLinkArm()
    >>> arm.hand([[0.0, 0.0]]).round(3).tolist()
    [[1.8, 0.0]]
    >>> arm.jacobian([[0.0, 0.0]]).round(3).tolist()
    [[[-0.0, -0.0], [1.8, 0.8]]]
    """

    upper: float = 1.0
    fore: float = 0.8

    def __post_init__(self):
        check_number(self.upper, "upper", low=0.0, low_open=True)
        check_number(self.fore, "fore", low=0.0, low_open=True)

    def hand(self, q) -> np.ndarray:
        """The hand's position, (n, 2), at the joint angles ``q``, (n, 2)."""
        q = as_float_array(q, "q", 2)
        a, b = q[:, 0], q[:, 0] + q[:, 1]
        return np.column_stack([self.upper * np.cos(a) + self.fore * np.cos(b),
                                self.upper * np.sin(a) + self.fore * np.sin(b)])

    def jacobian(self, q) -> np.ndarray:
        """``J[i, o, j] = d hand_o / d q_j`` at the joint angles ``q``, (n, 2, 2)."""
        q = as_float_array(q, "q", 2)
        a, b = q[:, 0], q[:, 0] + q[:, 1]
        J = np.empty((q.shape[0], 2, 2))
        J[:, 0, 0] = -self.upper * np.sin(a) - self.fore * np.sin(b)
        J[:, 0, 1] = -self.fore * np.sin(b)
        J[:, 1, 0] = self.upper * np.cos(a) + self.fore * np.cos(b)
        J[:, 1, 1] = self.fore * np.cos(b)
        return J


@dataclass
class Tracking:
    """What :func:`resolved_rate` did: the joint angles and hand positions of every step, and per target the
    distance left when it moved on.

    Examples
    --------
    >>> from lwprfq.envs.arm import TwoLinkArm, resolved_rate
    >>> arm = TwoLinkArm()
    >>> run = resolved_rate(arm, arm.jacobian, [0.3, 1.2], [[1.0, 0.8]], steps_per_target=10)
    >>> run.hand.shape, run.target_of_step.tolist() == [0] * 10
    ((11, 2), True)
    """

    joints: np.ndarray  #: (steps + 1, 2)
    hand: np.ndarray  #: (steps + 1, 2)
    target_of_step: np.ndarray  #: (steps,) the target each step went for
    final_error: np.ndarray  #: (n_targets,) the hand's distance to each target after its steps


def resolved_rate(arm: TwoLinkArm, jacobian, q0, targets, steps_per_target: int = 30, gain: float = 0.3,
                  damping: float = 1e-3) -> Tracking:
    """Move the hand to each target in turn with resolved-rate control on a given Jacobian.

    Each step measures the hand on the arm itself and moves the joints by
    ``dq = gain * J^T (J J^T + damping I)^-1 (target - hand)``, the damped
    least-squares inverse of ``J = jacobian(q)`` (a callable of one row of
    joint angles, shape (1, 2), returning (1, 2, 2): the learnt model's or
    the arm's own).

    Parameters
    ----------
    arm : TwoLinkArm
    jacobian : callable
    q0 : array of shape (2,)
        The joint angles at the start.
    targets : array of shape (n_targets, 2)
    steps_per_target : int, default=30
    gain : float in (0, 1], default=0.3
    damping : float >= 0, default=1e-3
        Keeps the step bounded near a singular J (arm stretched or folded).

    Examples
    --------
    Steered by the arm's own Jacobian, the hand reaches two targets:

    >>> import numpy as np
    >>> from lwprfq.envs.arm import TwoLinkArm, resolved_rate
    >>> arm = TwoLinkArm()
    >>> run = resolved_rate(arm, arm.jacobian, [0.3, 1.2], [[1.0, 0.8], [0.5, 1.2]])
    >>> run.joints.shape, bool(run.final_error.max() < 1e-3)
    ((61, 2), True)
    """
    steps_per_target = check_number(steps_per_target, "steps_per_target", low=1, integer=True)
    gain = check_number(gain, "gain", low=0.0, high=1.0, low_open=True)
    damping = check_number(damping, "damping", low=0.0)
    targets = as_float_array(targets, "targets", 2)
    q = as_float_array(q0, "q0", 1).copy()
    joints, hands, which = [q.copy()], [arm.hand(q[None])[0]], []
    final = np.empty(len(targets))
    for t, target in enumerate(targets):
        for _ in range(steps_per_target):
            J = np.asarray(jacobian(q[None])).reshape(2, 2)
            error = target - arm.hand(q[None])[0]
            q = q + gain * J.T @ np.linalg.solve(J @ J.T + damping * np.eye(2), error)
            joints.append(q.copy())
            hands.append(arm.hand(q[None])[0])
            which.append(t)
        final[t] = float(np.linalg.norm(target - hands[-1]))
    return Tracking(np.array(joints), np.array(hands), np.array(which), final)
