"""The scripted pick-and-place expert: a rule from (gripper, mover, place point) to a Fetch action.

The rule reads only the current state, and it is continuous in it: every choice between two motions is a
blend over a few millimetres (``_ramp``), so the learned controller can imitate it without memory and
without having to place a sharp edge exactly (behaviour cloning of a state -> action map). Table metres;
``gripper`` is the grip site (x, y, z), the finger opening w (each finger's travel) and its rate; ``mover`` the
moved object's centre; ``place`` where its centre goes.

1. *Holding* it (weight h: the mover between the fingers at grasp height, the fingers closed to an object's
   width and no longer closing): lift it straight up to the carrying height, carry it above the place point
   (the horizontal speed grows as it nears that height), lower it as it comes over the place point, and once it
   rests there open the fingers a little at a time.
2. *Not holding* it, and it rests on its place point: open the fingers, and once they have let go of it
   (``LET_GO_M``) rise clear (the step is done); rising sooner lifts it back up in the fingers.
3. Otherwise go and grasp it: away from it, rise to the travel height before moving across; above it, descend
   to the grasp height once the fingers are open (opened just wider than an object); there, close. Fingers
   shut on nothing open again and rise.

Moves are the per-axis clipped offsets to each sub-goal over the 5 cm bound (the fastest bounded move); the
gripper command is Fetch's (each finger's target is its position plus the command), so ``OPEN_M - w`` opens
the fingers to OPEN_M. The action is h x (1.) + (1 - h) x (2. or 3.).
"""

from __future__ import annotations

import numpy as np

from nesyctl.arm import constants as c

GRASP_OFFSET_M = 0.009  # the grip site this far above the object's centre: fingertips 3 mm above its bottom
TRAVEL_Z_M = 0.075  # grip-site height when moving empty: the fingertips clear a two-object stack (5 cm)
CARRY_LIFT_M = 0.035  # a held object's bottom is carried this far above the tallest stack top (5 cm)
OPEN_M = 0.018  # fingers opened for a grasp: faces 19 mm from the centre, 7 mm wider than the widest object
HELD_OPENING_M = 0.0138  # fingers closed this far (or less) around the mover, and stopped: it is held (the
#                          fingers stop at 9.5-12.5 mm on the objects; 0.6 mm of blend below this)
LET_GO_M = 0.015  # fingers opened this far have let go: contacts end at 10.9-14.3 mm (55 releases measured)
STALLED_M_S = 0.01  # fingers closing slower than this have met the object (free, they close at ~4 cm/s)
EMPTY_OPENING_M = 0.006  # closed this far: the fingers shut on nothing
SQUEEZE = -0.004  # the closing command: each finger's target 4 mm inside the object (a learned copy that
#                   squeezes half as hard still holds)
FINGER_RATE_M = 0.006  # a finger target at most this far from the finger: Fetch's fingers overshoot less
RELEASE = 0.004  # opening 4 mm per step when letting go (the fingers do not sweep the neighbours)
ALIGN_M = 0.004  # horizontal distance that counts as "above" a point (the blends run from here to BLEND_M)
BLEND_M = 0.012
NEAR_M = 0.003  # vertical distance that counts as "at" a height
PLACED_M = 0.003  # the mover's centre within this height of its place height: it rests there


def _ramp(value: np.ndarray, zero_at: float, one_at: float) -> np.ndarray:
    """0 at ``zero_at``, 1 at ``one_at``, linear between, clipped (either direction)."""
    return np.clip((value - zero_at) / (one_at - zero_at), 0.0, 1.0)


def _toward(goal: np.ndarray, point: np.ndarray) -> np.ndarray:
    return np.clip((goal - point) / c.MAX_DELTA_M, -1.0, 1.0)


def _holding(site, opening, rate, mover, place) -> np.ndarray:
    """The action while holding the mover: lift, carry, lower, release."""
    over_place = np.linalg.norm(mover[:, :2] - place[:, :2], axis=1)
    carry_z = np.maximum(place[:, 2], c.OBJECT_HEIGHT_M * 1.5) + c.OBJECT_HEIGHT_M / 2 + CARRY_LIFT_M
    across = _ramp(over_place, ALIGN_M, BLEND_M)  # 0 over the place point, 1 away from it
    height = place[:, 2] + across * (carry_z - place[:, 2]) - 0.002 * (1 - across)  # press lightly onto its rest
    speed = np.maximum(_ramp(mover[:, 2], carry_z - 0.02, carry_z - 0.005), 1 - across)  # up first, then across
    action = np.zeros((len(site), 4))
    action[:, :2] = _toward(site[:, :2] + (place[:, :2] - mover[:, :2]), site[:, :2]) * speed[:, None]
    action[:, 2] = _toward(site[:, 2] + (height - mover[:, 2]), site[:, 2])
    resting = (over_place < ALIGN_M) & (np.abs(mover[:, 2] - place[:, 2]) < PLACED_M)
    action[:, 3] = np.where(resting, RELEASE, SQUEEZE)
    action[resting, :3] = 0.0
    return action


def _fetching(site, opening, rate, mover, place) -> np.ndarray:
    """The action while not holding it: let go and rise at the place point, else go and grasp it."""
    to_mover = np.linalg.norm(site[:, :2] - mover[:, :2], axis=1)
    over_place = np.linalg.norm(mover[:, :2] - place[:, :2], axis=1)
    grasp_z = mover[:, 2] + GRASP_OFFSET_M
    away = _ramp(to_mover, ALIGN_M, BLEND_M)  # 0 above the mover, 1 away from it
    opened = _ramp(opening, OPEN_M - 0.004, OPEN_M - 0.002)  # Fetch's fingers overshoot: descend once open
    empty = opening <= EMPTY_OPENING_M
    target_z = grasp_z + away * (TRAVEL_Z_M - grasp_z)
    hold = np.maximum(target_z, np.minimum(site[:, 2], TRAVEL_Z_M))  # no lower than now: above it, not open yet,
    target_z = target_z + (1 - opened) * (hold - target_z)  # or closing on it at the grasp height
    target_z = np.where(empty, np.maximum(site[:, 2], grasp_z + 0.03), target_z)  # shut on nothing: up a little
    speed = np.maximum(_ramp(site[:, 2], TRAVEL_Z_M - 0.004, TRAVEL_Z_M - 0.001),  # the fingertips over a stack
                       1 - _ramp(to_mover, BLEND_M, 0.03))
    action = np.zeros((len(site), 4))
    action[:, :2] = _toward(mover[:, :2], site[:, :2]) * speed[:, None]
    action[:, 2] = _toward(target_z, site[:, 2])
    at_grasp = (1 - away) * _ramp(np.abs(site[:, 2] - grasp_z), NEAR_M + 0.002, NEAR_M) * ~empty  # close there
    action[:, 3] = at_grasp * SQUEEZE + (1 - at_grasp) * np.clip(OPEN_M - opening, -FINGER_RATE_M, FINGER_RATE_M)
    done = (over_place < ALIGN_M) & (np.abs(mover[:, 2] - place[:, 2]) < PLACED_M)
    action[done, :2] = 0.0
    let_go = _ramp(opening[done], LET_GO_M - 0.001, LET_GO_M)  # rise only once the fingers have let go
    action[done, 2] = _toward(np.full(done.sum(), TRAVEL_Z_M), site[done, 2]) * let_go
    action[done, 3] = np.clip(OPEN_M - opening[done], -FINGER_RATE_M, FINGER_RATE_M)
    return action


def holding_weight(gripper: np.ndarray, mover: np.ndarray) -> np.ndarray:
    """(B,) in [0, 1]: how surely the fingers hold the mover (module docstring)."""
    site, opening, rate = gripper[:, :3], gripper[:, 3], gripper[:, 4]
    to_mover = np.linalg.norm(site[:, :2] - mover[:, :2], axis=1)
    offset = np.abs(site[:, 2] - mover[:, 2] - GRASP_OFFSET_M)
    return (_ramp(to_mover, 0.012, 0.008) * _ramp(offset, 0.012, 0.008) * _ramp(opening, HELD_OPENING_M,
            HELD_OPENING_M - 0.0006) * _ramp(opening, EMPTY_OPENING_M, EMPTY_OPENING_M + 0.001)
            * _ramp(np.abs(rate), STALLED_M_S, 0.3 * STALLED_M_S))


def expert_action(gripper: np.ndarray, mover: np.ndarray, place: np.ndarray) -> np.ndarray:
    """(B, 5), (B, 3), (B, 3) -> (B, 4) actions in [-1, 1] (the module docstring's rule)."""
    gripper = np.asarray(gripper, dtype=np.float64).reshape(-1, 5)
    mover = np.asarray(mover, dtype=np.float64).reshape(-1, 3)
    place = np.asarray(place, dtype=np.float64).reshape(-1, 3)
    site, opening, rate = gripper[:, :3], gripper[:, 3], gripper[:, 4]
    held = holding_weight(gripper, mover)[:, None]
    return held * _holding(site, opening, rate, mover, place) + (1 - held) * _fetching(site, opening, rate, mover,
                                                                                       place)
