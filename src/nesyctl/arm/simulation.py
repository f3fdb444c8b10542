"""The physics of the arm world: Fetch's set-up and control, the objects' state, contacts, camera frames.

:class:`ArmSimulation` owns one MuJoCo model (:mod:`nesyctl.arm.mjcf`) and its data. Control follows Fetch's
``_set_action`` exactly: the mocap body is put at the gripper link plus the bounded delta (at most 5 cm per
axis), the gripper points down, and each finger's position target is its current position plus the gripper
command (so +1 opens fully, -1 squeezes, and a small value opens or closes by that many metres); then 20
physics steps of 2 ms. One addition: the mocap target never goes below the height where the fingertips
would touch the table, so the arm cannot drive itself into it.

Everything the caller reads is in table coordinates (:mod:`nesyctl.arm.table`).
"""

from __future__ import annotations

import copy
import ctypes.util
import os

import numpy as np

from nesyctl.arm import constants as c
from nesyctl.arm.mjcf import CAMERA, FINGER_ACTUATORS, OBJECT_IDS, scene_xml
from nesyctl.arm.table import HALF as WORKSPACE_HALF
from nesyctl.arm.table import table_from_world, world_delta, world_from_table
from nesyctl.errors import RenderingUnavailableError

RENDER_LIBRARIES = {  # MUJOCO_GL -> (the library it loads, how to install it)
    "egl": ("EGL", "Mesa's EGL: sudo apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri"),
    "osmesa": ("OSMesa", "OSMesa: sudo apt-get install -y libosmesa6, or MUJOCO_GL=egl with Mesa's EGL"),
}

try:
    import mujoco  # nesyctl.arm (this package) has set MUJOCO_GL before this line runs
except (RuntimeError, ImportError) as _error:  # a MUJOCO_GL value with no backend here, or one PyOpenGL refuses
    _why = " ".join(str(_error).split())[:200]
    raise RenderingUnavailableError(f"MuJoCo would not start: {_why}; set MUJOCO_GL=egl (or osmesa) and "
                                    "PYOPENGL_PLATFORM to the same, or unset both") from None

FINGERTIP_BELOW_GRIP_M = 0.0185  # the finger pads reach 18.5 mm below Fetch's grip site
TABLE_CLEARANCE_M = 0.002  # the mocap keeps the fingertips at least this far above the table
HOME = np.array([WORKSPACE_HALF, c.WORKSPACE_M + 0.05, 0.20])  # table frame: 5 cm beyond the near edge, 20 cm up
REACH_MARGIN_M = 0.08  # the mocap target stays within the workspace plus this


class ArmSimulation:
    """Fetch, the table and the 16 objects, of which a scene uses some (``reset``)."""

    def __init__(self) -> None:
        self.mujoco = mujoco
        self.model = mujoco.MjModel.from_xml_string(scene_xml())
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.grip_site = m.site("robot0:grip").id
        self.gripper_body = m.body("robot0:gripper_link").id
        self.finger_bodies = (m.body("robot0:l_gripper_finger_link").id, m.body("robot0:r_gripper_finger_link").id)
        self.finger_qpos = [int(m.joint(name).qposadr[0]) for name in FINGER_ACTUATORS]
        self.finger_dof = [int(m.joint(name).dofadr[0]) for name in FINGER_ACTUATORS]
        self.finger_actuators = [m.actuator(name).id for name in FINGER_ACTUATORS]
        self.object_bodies = {item: m.body(item).id for item in OBJECT_IDS}
        self.object_qpos = {item: int(m.joint(f"{item}:joint").qposadr[0]) for item in OBJECT_IDS}
        self.object_dof = {item: int(m.joint(f"{item}:joint").dofadr[0]) for item in OBJECT_IDS}
        self.object_geoms = {item: [g for g in range(m.ngeom) if m.geom_bodyid[g] == body]
                             for item, body in self.object_bodies.items()}
        mocap = m.body("robot0:mocap").id
        m.geom_rgba[m.geom_bodyid == mocap, 3] = 0.0  # Fetch draws its mocap target as long green bars
        self._contype = m.geom_contype.copy()
        self._conaffinity = m.geom_conaffinity.copy()
        self._parked = self.data.qpos.copy()
        self.ids: tuple[str, ...] = ()
        self._home = self._set_up()
        self._contacts: list[int] | None = None
        self._contacts_at = -1.0
        self._renderer = None
        self._renderer_size: tuple[int, int] | None = None

    # ---- set-up --------------------------------------------------------------------------------------

    def _set_up(self):
        """Fetch's ``_env_setup``, then the arm moves to HOME, clear of the camera's view of the workspace."""
        mujoco, m, d = self.mujoco, self.model, self.data
        for item in OBJECT_IDS:
            self._park(item)
        for name, value in c.INITIAL_SLIDES.items():
            d.qpos[m.joint(name).qposadr[0]] = value
        for weld in np.flatnonzero(m.eq_type == mujoco.mjtEq.mjEQ_WELD):  # reset_mocap_welds
            m.eq_data[weld, :7] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
        mujoco.mj_forward(m, d)
        d.mocap_pos[0] = d.site_xpos[self.grip_site] + np.array(c.GRIPPER_START_OFFSET)
        d.mocap_quat[0] = c.GRIPPER_QUAT
        for _ in range(c.SETUP_STEPS):
            mujoco.mj_step(m, d, nstep=c.N_SUBSTEPS)
        for _ in range(30):
            move = np.clip(HOME - self.gripper()[:3], -c.MAX_DELTA_M, c.MAX_DELTA_M) / c.MAX_DELTA_M
            self.step(move, 1.0)
        return copy.copy(d)

    def _park(self, item: str) -> None:
        """Out of the camera's view, out of every collision, held up against gravity."""
        d, m = self.data, self.model
        address = self.object_qpos[item]
        d.qpos[address:address + 7] = self._parked[address:address + 7]
        d.qvel[self.object_dof[item]:self.object_dof[item] + 6] = 0.0
        for geom in self.object_geoms[item]:
            m.geom_contype[geom], m.geom_conaffinity[geom] = 0, 0
        m.body_gravcomp[self.object_bodies[item]] = 1.0

    def reset(self, ids: tuple[str, ...], positions: np.ndarray) -> None:
        """Objects ``ids`` at table positions (n, 2) (resting on the table) or (n, 3); the rest parked."""
        mujoco, m, d = self.mujoco, self.model, self.data
        self.data = d = copy.copy(self._home)
        positions = np.asarray(positions, dtype=np.float64)
        if positions.shape[1] == 2:
            positions = np.column_stack([positions, np.full(len(positions), c.OBJECT_HEIGHT_M / 2)])
        self.ids = tuple(ids)
        self._contacts = None
        for item in OBJECT_IDS:
            if item not in self.ids:
                self._park(item)
        for item, point in zip(self.ids, positions, strict=True):
            address = self.object_qpos[item]
            d.qpos[address:address + 3] = world_from_table(point)
            d.qpos[address + 3:address + 7] = (1.0, 0.0, 0.0, 0.0)
            d.qvel[self.object_dof[item]:self.object_dof[item] + 6] = 0.0
            for geom in self.object_geoms[item]:
                m.geom_contype[geom], m.geom_conaffinity[geom] = self._contype[geom], self._conaffinity[geom]
            m.body_gravcomp[self.object_bodies[item]] = 0.0
        mujoco.mj_forward(m, d)

    # ---- control -------------------------------------------------------------------------------------

    def step(self, delta: np.ndarray, grip: float) -> None:
        """One control step: the end effector moves by ``MAX_DELTA_M * delta`` (table axes, each in [-1, 1]),
        the fingers by ``grip`` (Fetch's convention)."""
        mujoco, m, d = self.mujoco, self.model, self.data
        move = world_delta(np.clip(delta, -1.0, 1.0) * c.MAX_DELTA_M)
        target = d.xpos[self.gripper_body] + move  # Fetch: reset_mocap2body_xpos, then + delta
        grip_target = table_from_world(d.site_xpos[self.grip_site] + move)
        lowest = FINGERTIP_BELOW_GRIP_M + TABLE_CLEARANCE_M
        clipped = np.clip(grip_target, [-REACH_MARGIN_M, -REACH_MARGIN_M, lowest],
                          [c.WORKSPACE_M + REACH_MARGIN_M, c.WORKSPACE_M + 2 * REACH_MARGIN_M, 0.35])
        d.mocap_pos[0] = target + (world_from_table(clipped) - world_from_table(grip_target))
        d.mocap_quat[0] = c.GRIPPER_QUAT
        grip = float(np.clip(grip, -1.0, 1.0))
        for address, actuator in zip(self.finger_qpos, self.finger_actuators, strict=True):
            d.ctrl[actuator] = d.qpos[address] + grip  # Fetch: ctrl = qpos + action (clipped to 0 - 0.2)
        mujoco.mj_step(m, d, nstep=c.N_SUBSTEPS)

    # ---- state (table frame) ---------------------------------------------------------------------------

    def gripper(self) -> np.ndarray:
        """(5,): the grip site (x, y, z), the finger opening (each finger's travel, 0 - 0.05 m) and its rate
        (m/s; Fetch's gripper_state and gripper_vel, averaged over the two fingers)."""
        opening = float(np.mean(self.data.qpos[self.finger_qpos]))
        rate = float(np.mean(self.data.qvel[self.finger_dof]))
        return np.append(table_from_world(self.data.site_xpos[self.grip_site]), [opening, rate])

    def positions(self) -> np.ndarray:
        """(n, 3) centres of the scene's objects, in ``ids`` order."""
        return table_from_world(np.array([self.data.xpos[self.object_bodies[i]] for i in self.ids]).reshape(-1, 3))

    def speeds(self) -> np.ndarray:
        """(n,) linear speeds, m/s."""
        return np.array([np.linalg.norm(self.data.qvel[self.object_dof[i]:self.object_dof[i] + 3]) for i in self.ids])

    def tilts_deg(self) -> np.ndarray:
        """(n,) angle between each object's up axis and the vertical."""
        ups = [self.data.xmat[self.object_bodies[i]].reshape(3, 3)[2, 2] for i in self.ids]
        return np.degrees(np.arccos(np.clip(ups, -1.0, 1.0)))

    def finger_contacts(self) -> list[int]:
        """Per object: how many fingers (0, 1, 2) touch it now (computed once per step)."""
        if self._contacts_at == self.data.time and self._contacts is not None:
            return list(self._contacts)
        d, m = self.data, self.model
        first = m.geom_bodyid[d.contact.geom1[: d.ncon]]
        second = m.geom_bodyid[d.contact.geom2[: d.ncon]]
        counts = []
        for item in self.ids:
            body = self.object_bodies[item]
            fingers = {int(f) for f in np.concatenate([first[second == body], second[first == body]])}
            counts.append(len(fingers & set(self.finger_bodies)))
        self._contacts, self._contacts_at = counts, self.data.time
        return list(counts)

    @property
    def time(self) -> float:
        return float(self.data.time)

    # ---- camera ----------------------------------------------------------------------------------------

    def render(self, width: int, height: int, depth: bool = False) -> np.ndarray:
        """The top camera's (height, width, 3) uint8 frame, or its (height, width) depth in metres."""
        if self._renderer is None or self._renderer_size != (width, height):
            self.close_renderer()
            backend = os.environ.get("MUJOCO_GL", "").lower().strip()
            if backend in RENDER_LIBRARIES and ctypes.util.find_library(RENDER_LIBRARIES[backend][0]) is None:
                raise RenderingUnavailableError(f"MuJoCo cannot render here: MUJOCO_GL={backend} needs "
                                                f"{RENDER_LIBRARIES[backend][1]}")
            try:
                self._renderer = self.mujoco.Renderer(self.model, height=height, width=width)
            except Exception as error:  # a library that is there but opens no context
                raise RenderingUnavailableError(
                    f"MuJoCo cannot render here (MUJOCO_GL={backend}: {' '.join(str(error).split())[:160]}); "
                    f"{RENDER_LIBRARIES.get(backend, RENDER_LIBRARIES['egl'])[1]}") from None
            self._renderer_size = (width, height)
        renderer = self._renderer
        if depth:
            renderer.enable_depth_rendering()
        renderer.update_scene(self.data, camera=CAMERA)
        frame = renderer.render().copy()
        if depth:
            renderer.disable_depth_rendering()
        return frame

    def close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer, self._renderer_size = None, None
