"""One simulated kitchen: model, data, renderer, the effector (arm or hand), grasping, ground truth.

``World(opts)`` builds the scene; ``reset(rng)`` samples a layout; ``act(delta_m, grip)`` runs one
5 Hz control step; ``render()`` gives every camera's frame; ``tracked_px()`` the projected
ground-truth point with its visibility. Grasping is a weld that switches on when the gripper (or
hand) closes within ``GRASP_RADIUS_M`` of a graspable object and off when it opens. The world
variant (``SceneOptions.world``, sim/worlds.py) sets the reset's ranges; in ``affordances`` the
door handle is graspable too (a point ``connect``, so the door keeps its hinge).
"""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from typing import Callable  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from sim import CHUNKS, SUBSTEPS  # noqa: E402
from sim import layout as L  # noqa: E402
from sim.arm import Arm  # noqa: E402
from sim.hand import Hand  # noqa: E402
from sim.appearance import GRIPPER_MARKER_GEOM, HAND_PALM_GEOM, HAND_POINT_SITE  # noqa: E402
from pipeline.errors import ConfigError  # noqa: E402
from sim.cameras import CAMERA_SPECS, CAMERAS, project  # noqa: E402
from sim.scene import DOOR_GRASP, GRASPABLE, SceneOptions, build_xml  # noqa: E402
from sim.worlds import world_spec  # noqa: E402

GRASP_RADIUS_M = 0.03
DOOR_GRASP_RADIUS_M = 0.08  # the handle is held from outside, where the open fingers (or the hand) clear the door
HOME_TCP = np.array([0.0, 0.26, 0.20])
FIXTURE_JOINTS = ("microwave_door", "button", "knob")
DOOR = "microwave_door"
HANDLE_IN_DOOR_M = (-L.DOOR_WIDTH_M + 0.02, -0.020, 0.0)  # the handle's outer face, door frame (sim.scene._fixtures)


def object_columns(opts: SceneOptions) -> list[str]:
    cols = [f"{n}.{c}" for n in opts.movable() for c in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    return cols + ["microwave_door.rad", "button.m", "knob.rad"]


class World:
    def __init__(self, opts: SceneOptions = SceneOptions(), cameras: tuple[str, ...] = CAMERAS):
        self.opts, self.cameras = opts, tuple(cameras)
        self.model = mujoco.MjModel.from_xml_string(build_xml(opts))
        self.data = mujoco.MjData(self.model)
        self.size = opts.image_size
        self.renderer = mujoco.Renderer(self.model, self.size, self.size)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
                     mujoco.mjtRndFlag.mjRND_SKYBOX, mujoco.mjtRndFlag.mjRND_FOG):
            self.renderer.scene.flags[flag] = 0
        self.effector = Arm(self) if opts.robot else Hand(self)
        self.tcp_site = self.model.site("tcp").id
        self.movable = opts.movable()
        self._qadr = {n: int(self.model.joint(n).qposadr[0]) for n in self.movable + list(FIXTURE_JOINTS)}
        self._eq = {n: self.model.equality(f"grasp_{n}").id for n in GRASPABLE}
        self.spec = world_spec(opts.world)
        self.graspable: tuple[str, ...] = GRASPABLE
        if self.spec.door_graspable:
            self.graspable = GRASPABLE + (DOOR,)
            self._eq[DOOR] = self.model.equality(DOOR_GRASP).id
        self._eff_body = self.model.body("gripper" if opts.robot else "hand").id
        self.held: str | None = None
        self.closed = False  # last gripper command; grasping triggers on the open -> closed edge
        self.on_chunk: Callable[[World], None] | None = None  # e.g. sticky success checks
        self.marker = self.model.geom(GRIPPER_MARKER_GEOM).id if opts.robot else None
        self.hand_point = None if opts.robot else self.model.site(HAND_POINT_SITE).id
        self.hand_palm = None if opts.robot else self.model.geom(HAND_PALM_GEOM).id
        self.layout: L.Layout | None = None
        self.task_start: dict[str, np.ndarray] = {}  # movable object -> (3,) m where the current task began

    # -- state -------------------------------------------------------------------------------
    def reset(self, rng: np.random.Generator, regions: dict | None = None) -> L.Layout:
        """A new layout from ``rng``; ``regions`` overrides some objects' regions on top of the world's
        (play's wider pot region, ``sim.play.play_episode``)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.eq_active[:] = 0
        self.held, self.closed = None, False
        lay = L.sample_layout(rng, self.movable, {**self.spec.regions, **(regions or {})} or None, self.spec.door_deg)
        for n in self.movable:
            x, y = lay.xy[n]
            a = self._qadr[n]
            z = {"pot": 0.0, "lid": 0.0045, "carrot": L.CARROT_RADIUS_M}.get(n, L.BLOCK_HALF_M)
            yaw = lay.yaw[n]
            d.qpos[a:a + 7] = [x, y, z + 0.001, np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
        d.qpos[self._qadr["microwave_door"]] = np.deg2rad(lay.door_deg)
        self.effector.reset(HOME_TCP + rng.uniform(-0.03, 0.03, 3))
        mujoco.mj_forward(m, d)
        mujoco.mj_step(m, d, nstep=60)  # let the objects settle
        self.layout = lay
        self.mark_task_start()
        return lay

    def place(self, body: str, xy: tuple[float, float]) -> None:
        """Move a movable object's centre to ``xy`` (m), keeping its height and yaw, and let the
        scene settle (a play start that is another task's end state, e.g. the pot on the stove)."""
        if body not in self.movable:
            raise ConfigError(f"cannot place {body!r}: this world's movable objects are {self.movable}")
        a, v = self._qadr[body], int(self.model.joint(body).dofadr[0])
        self.data.qpos[a:a + 2] = xy
        self.data.qvel[v:v + 6] = 0.0  # the free joint's 6 velocities
        mujoco.mj_forward(self.model, self.data)
        mujoco.mj_step(self.model, self.data, nstep=60)
        self.mark_task_start()

    def mark_task_start(self) -> None:
        """Remember where every movable object is now: relative detectors (a push) measure from here."""
        self.task_start = {n: self.pos(n) for n in self.movable}

    def tcp(self) -> np.ndarray:
        return self.data.site_xpos[self.tcp_site].copy()

    def pos(self, body: str) -> np.ndarray:
        return self.data.xpos[self.model.body(body).id].copy()

    def joint(self, name: str) -> float:
        return float(self.data.qpos[self._qadr[name]])

    def object_state(self) -> np.ndarray:
        d = self.data
        rows = [d.qpos[self._qadr[n]:self._qadr[n] + 7] for n in self.movable]
        return np.concatenate(rows + [np.array([self.joint(j) for j in FIXTURE_JOINTS])])

    # -- control -----------------------------------------------------------------------------
    def act(self, delta_m: np.ndarray, grip: float) -> None:
        """One control step: move the tool centre point by ``delta_m`` (3,) m; grip > 0 closes."""
        self._grasp(grip > 0, closing_edge=grip > 0 and not self.closed)
        self.closed = grip > 0
        self.effector.act(np.asarray(delta_m, float), grip > 0)

    def run_chunk(self) -> None:
        mujoco.mj_step(self.model, self.data, nstep=SUBSTEPS // CHUNKS)
        if self.on_chunk is not None:
            self.on_chunk(self)

    def grasp_point(self, name: str) -> np.ndarray:
        if name == DOOR:
            b = self.model.body(DOOR).id
            return self.data.xpos[b] + self.data.xmat[b].reshape(3, 3) @ np.asarray(HANDLE_IN_DOOR_M)
        p = self.pos(name)
        return p + np.array([0, 0, 0.012]) if name == "lid" else p

    def _grasp(self, close: bool, closing_edge: bool) -> None:
        m, d = self.model, self.data
        if not close and self.held is not None:
            d.eq_active[self._eq[self.held]] = 0
            self.held = None
        elif closing_edge and self.held is None:
            tcp = self.tcp()
            best = min(self.graspable, key=lambda n: np.linalg.norm(self.grasp_point(n) - tcp))
            if best == DOOR and np.linalg.norm(self.grasp_point(best) - tcp) < DOOR_GRASP_RADIUS_M:
                self._hold_door(tcp)
            elif np.linalg.norm(self.grasp_point(best) - tcp) < GRASP_RADIUS_M:
                a, b = self._eff_body, m.body(best).id
                qai = np.zeros(4)
                mujoco.mju_negQuat(qai, d.xquat[a])
                p, q = np.zeros(3), np.zeros(4)
                mujoco.mju_rotVecQuat(p, d.xpos[b] - d.xpos[a], qai)  # pose of the object in the effector frame
                mujoco.mju_mulQuat(q, qai, d.xquat[b])
                e = self._eq[best]
                m.eq_data[e, 3:6], m.eq_data[e, 6:10] = p, q
                d.eq_active[e] = 1
                self.held = best

    def _hold_door(self, tcp: np.ndarray) -> None:
        """Pin the tool centre point to the door where it is now (a connect: the door keeps its hinge)."""
        m, d = self.model, self.data
        e = self._eq[DOOR]
        for k, body in ((0, self._eff_body), (3, m.body(DOOR).id)):  # the point in each body's frame
            m.eq_data[e, k:k + 3] = d.xmat[body].reshape(3, 3).T @ (tcp - d.xpos[body])
        d.eq_active[e] = 1
        self.held = DOOR

    # -- observation ---------------------------------------------------------------------------
    def render(self) -> dict[str, np.ndarray]:
        out = {}
        for cam in self.cameras:
            self.renderer.update_scene(self.data, camera=cam)
            out[cam] = self.renderer.render().copy()  # (H, W, 3) uint8
        return out

    def tracked_point(self) -> np.ndarray:
        d = self.data
        return (d.geom_xpos[self.marker] if self.marker is not None else d.site_xpos[self.hand_point]).copy()

    def tracked_px(self) -> dict[str, tuple[np.ndarray, bool]]:
        """camera -> ((2,) px, visible). Visible: in front, inside the image, not occluded."""
        m, d = self.model, self.data
        p = self.tracked_point()
        own = {self.marker} if self.marker is not None else {self.hand_palm}
        out = {}
        for cam in self.cameras:
            cid = m.camera(cam).id
            cpos, cmat = d.cam_xpos[cid], d.cam_xmat[cid].reshape(3, 3)
            px, front = project(cpos, cmat, CAMERA_SPECS[cam].fovy_deg, self.size, self.size, p[None])
            px = px[0]
            vis = bool(front[0]) and 0 <= px[0] < self.size and 0 <= px[1] < self.size
            if vis:
                vec = p - cpos
                dist = float(np.linalg.norm(vec))
                gid = np.array([-1], np.int32)
                hit = mujoco.mj_ray(m, d, cpos, vec / dist, None, 1, -1, gid)
                vis = hit < 0 or int(gid[0]) in own or hit > dist - 0.004
            out[cam] = (px, vis)
        return out
