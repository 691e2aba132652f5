"""The kitchen scene as MJCF, built from primitive geoms only (software rendering stays fast).

``build_xml(SceneOptions(...))`` returns the XML string. Two variants share everything but the
effector: ``robot=True`` has the 6-DOF arm with a parallel gripper (play data, evaluation),
``robot=False`` hides the robot and adds a kinematic (mocap) hand (hand demonstrations).
Collision bits: 1 objects and fixtures, 2 arm/hand, 4 table; the arm touches objects only.
"""
from __future__ import annotations

from dataclasses import dataclass

from sim import PHYSICS_DT_S
from sim import layout as L
from sim.appearance import GRIPPER_MARKER_GEOM, GRIPPER_MARKER_RADIUS_M, GRIPPER_MARKER_RGBA, HAND_SKIN_RGBA, POT_COLOURS
from sim.appearance import OBJECT_RGBA as C
from sim.cameras import CAMERAS, camera_xml

GRASPABLE = ("carrot", "lid", "green_block", "red_block", "blue_block")
BLOCKS = ("green_block", "red_block", "blue_block")
OOD_BLOCKS = ("purple_block", "cyan_block")
DOOR_GRASP = "grasp_microwave_door"  # the equality that holds the door by its handle (affordances world)


@dataclass(frozen=True)
class SceneOptions:
    robot: bool = True  # False: no arm, a skin-coloured mocap hand instead
    # out-of-distribution look (0 = the training scene): 1 = the dev OOD scene (checker table, cool
    # light, distractors; what thresholds may be tuned on); 2 = the test OOD scene (another table
    # texture and colours, another light; reported only, never tuned on). True reads as 1.
    ood: int = 0
    camera_shift_deg: float = 0.0
    axis: str = "yaw"  # yaw | pitch
    image_size: int = 128
    world: str = "kitchen"  # the world variant (sim/worlds.py); "affordances" adds a graspable door handle
    pot_colour: str = "grey"  # the pot's look (sim.appearance.POT_COLOURS); "grey": every stored log

    def __post_init__(self):
        if self.pot_colour not in POT_COLOURS:
            from pipeline.errors import ConfigError
            raise ConfigError(f"unknown pot colour {self.pot_colour!r}; choices: {sorted(POT_COLOURS)}. "
                              "Fix: [sim] pot_colour = \"grey\" (the default)")

    def movable(self) -> list[str]:
        return ["pot", "lid", "carrot", *BLOCKS, *(OOD_BLOCKS if self.ood else ())]


def _rgba(name: str, rgba=None) -> str:
    return " ".join(f"{v:g}" for v in (C[name] if rgba is None else rgba))


def _obj(ct: str = "1", ca: str = "7") -> str:
    return f'contype="{ct}" conaffinity="{ca}"'


def _arm() -> str:
    a, j = _rgba("arm"), _rgba("arm_joint")
    m = " ".join(f"{v:g}" for v in GRIPPER_MARKER_RGBA)
    arm = 'contype="2" conaffinity="1"'
    return f"""
    <body name="base" pos="0 0 0">
      <geom type="cylinder" size="0.06 0.03" pos="0 0 0.03" rgba="{j}" contype="0" conaffinity="0"/>
      <body name="waist_link" pos="0 0 0.06" gravcomp="1">
        <joint name="waist" axis="0 0 1" range="-2.8 2.8"/>
        <geom type="cylinder" size="0.045 0.03" pos="0 0 0.03" rgba="{a}" contype="0" conaffinity="0"/>
        <body name="shoulder_link" pos="0 0 {L.SHOULDER_Z_M - 0.06:g}" gravcomp="1">
          <joint name="shoulder" axis="1 0 0" range="-1.9 1.9"/>
          <geom type="capsule" fromto="0 0 0 0 0 {L.UPPER_ARM_M:g}" size="0.024" rgba="{a}" {arm}/>
          <body name="elbow_link" pos="0 0 {L.UPPER_ARM_M:g}" gravcomp="1">
            <joint name="elbow" axis="1 0 0" range="-2.8 1.8"/>
            <geom type="sphere" size="0.03" rgba="{j}" {arm}/>
            <geom type="capsule" fromto="0 0 0 0 {L.FOREARM_M / 2:g} 0" size="0.021" rgba="{a}" {arm}/>
            <body name="forearm_link" pos="0 {L.FOREARM_M / 2:g} 0" gravcomp="1">
              <joint name="forearm_roll" axis="0 1 0" range="-3 3"/>
              <geom type="capsule" fromto="0 0 0 0 {L.FOREARM_M / 2:g} 0" size="0.019" rgba="{a}" {arm}/>
              <body name="wrist_link" pos="0 {L.FOREARM_M / 2:g} 0" gravcomp="1">
                <joint name="wrist_angle" axis="1 0 0" range="-2.6 2.6"/>
                <geom type="sphere" size="0.024" rgba="{j}" {arm}/>
                <geom type="capsule" fromto="0 0 0 0 0.035 0" size="0.018" rgba="{a}" {arm}/>
                <body name="gripper" pos="0 0.04 0" gravcomp="1">
                  <joint name="wrist_rotate" axis="0 1 0" range="-3 3"/>
                  <geom name="gripper_palm" type="box" size="0.038 0.02 0.016" pos="0 0.02 0" rgba="{j}" {arm}/>
                  <geom name="marker_stalk" type="capsule" fromto="0 0.02 -0.016 0 0.02 -0.028" size="0.005" rgba="{a}" contype="0" conaffinity="0"/>
                  <geom name="{GRIPPER_MARKER_GEOM}" type="sphere" size="{GRIPPER_MARKER_RADIUS_M:g}" pos="0 0.02 {-0.028 - GRIPPER_MARKER_RADIUS_M:g}" rgba="{m}" contype="0" conaffinity="0"/>
                  <body name="finger_left" pos="0.008 0.04 0" gravcomp="1">
                    <joint name="finger_left" type="slide" axis="1 0 0" range="0 0.03"/>
                    <geom type="box" size="0.005 0.034 0.012" pos="0.005 0.034 0" rgba="{a}" {arm} friction="0.4 0.01 0.001"/>
                  </body>
                  <body name="finger_right" pos="-0.008 0.04 0" gravcomp="1">
                    <joint name="finger_right" type="slide" axis="-1 0 0" range="0 0.03"/>
                    <geom type="box" size="0.005 0.034 0.012" pos="-0.005 0.034 0" rgba="{a}" {arm} friction="0.4 0.01 0.001"/>
                  </body>
                  <site name="tcp" pos="0 {L.WRIST_TO_TCP_M - 0.04:g} 0" size="0.004"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>"""


def _hand() -> str:
    s = " ".join(f"{v:g}" for v in HAND_SKIN_RGBA)
    hand = 'contype="2" conaffinity="1"'
    fingers = "\n".join(
        f'<geom name="hand_finger{i}" type="capsule" fromto="{x:g} 0.045 0 {x:g} {0.045 + ln:g} -0.012" '
        f'size="0.0085" rgba="{s}" {hand}/>'
        for i, (x, ln) in enumerate([(-0.028, 0.060), (-0.0095, 0.072), (0.0095, 0.068), (0.028, 0.054)]))
    return f"""
    <body name="hand" mocap="true" pos="0 0.15 0.25">
      <geom name="hand_palm" type="box" size="0.040 0.046 0.012" rgba="{s}" {hand}/>
      {fingers}
      <geom name="hand_thumb" type="capsule" fromto="-0.040 -0.005 -0.004 -0.066 0.040 -0.014" size="0.010" rgba="{s}" {hand}/>
      <geom name="sleeve" type="capsule" fromto="0 -0.06 0.012 0 -0.30 0.16" size="0.032" rgba="{_rgba('sleeve')}" contype="0" conaffinity="0"/>
      <site name="hand_point" pos="0 0 0.012" size="0.003"/>
      <site name="tcp" pos="0 0.06 -0.014" size="0.004"/>
    </body>"""


def _block(name: str) -> str:
    h = L.BLOCK_HALF_M
    return f"""
    <body name="{name}" pos="0 0 {h:g}"><freejoint name="{name}"/>
      <geom name="{name}" type="box" size="{h:g} {h:g} {h:g}" rgba="{_rgba(name)}" mass="0.08" {_obj()}/></body>"""


def _pot(colour: str = "grey") -> str:
    h, t, wz, rgba = L.POT_HALF_M, 0.003, L.POT_WALL_TOP_Z, _rgba("pot", POT_COLOURS[colour])
    walls = "\n".join(
        f'<geom type="box" size="{sx:g} {sy:g} {(wz - 0.006) / 2:g}" pos="{px:g} {py:g} {(wz + 0.006) / 2:g}" rgba="{rgba}" {_obj()}/>'
        for sx, sy, px, py in [(t, h, h - t, 0), (t, h, -h + t, 0), (h, t, 0, h - t), (h, t, 0, -h + t)])
    return f"""
    <body name="pot" pos="0 0 0"><freejoint name="pot"/>
      <geom type="box" size="{h:g} {h:g} 0.003" pos="0 0 0.003" rgba="{rgba}" mass="0.3" friction="0.4 0.01 0.001" {_obj()}/>
      {walls}
      <geom type="box" size="0.018 0.012 0.004" pos="0 {-h - 0.012:g} 0.045" rgba="{_rgba("handle")}" {_obj()}/>
      <geom type="box" size="0.018 0.012 0.004" pos="0 {h + 0.012:g} 0.045" rgba="{_rgba("handle")}" {_obj()}/></body>"""


def _lid() -> str:
    h = L.LID_HALF_M
    return f"""
    <body name="lid" pos="0 0 0.004"><freejoint name="lid"/>
      <geom type="box" size="{h:g} {h:g} 0.004" rgba="{_rgba("lid")}" mass="0.1" {_obj()}/>
      <geom type="box" size="0.025 0.008 0.008" pos="0 0 0.012" rgba="{_rgba("handle")}" mass="0.02" {_obj()}/></body>"""


def _carrot() -> str:
    r, hl = L.CARROT_RADIUS_M, L.CARROT_HALF_LEN_M
    return f"""
    <body name="carrot" pos="0 0 {r:g}"><freejoint name="carrot"/>
      <geom name="carrot" type="capsule" fromto="{-hl:g} 0 0 {hl:g} 0 0" size="{r:g}" rgba="{_rgba("carrot")}" mass="0.05" condim="6" friction="0.9 0.01 0.005" {_obj()}/>
      <geom type="capsule" fromto="{hl:g} 0 0 {hl + 0.018:g} 0 0.004" size="0.005" rgba="{_rgba("carrot_leaf")}" mass="0.005" {_obj()}/></body>"""


def _fixtures(firm_door: bool = False, door_rgba=None) -> str:
    # firm_door (affordances world): a stiff door limit, so the kinematic hand cannot swing the door
    # through the microwave (its soft default gives way to a mocap body pushing on)
    limit = ' solreflimit="0.001 1" solimplimit="0.99 0.999 0.001"' if firm_door else ""
    mx, my = L.MICROWAVE_XY
    hx, hy, hz = L.MICROWAVE_HALF
    mw, w = _rgba("microwave"), 0.006
    hinge_x, hinge_y = L.DOOR_HINGE_XY
    dw = L.DOOR_WIDTH_M
    bx, by = L.BUTTON_XY
    sx, sy = L.STOVE_XY
    kx, ky = L.KNOB_XY
    return f"""
    <body name="microwave" pos="{mx:g} {my:g} 0">
      <geom type="box" size="{hx:g} {hy:g} {w:g}" pos="0 0 {w:g}" rgba="{mw}" {_obj()}/>
      <geom type="box" size="{hx:g} {hy:g} {w:g}" pos="0 0 {2 * hz - w:g}" rgba="{mw}" {_obj()}/>
      <geom type="box" size="{w:g} {hy:g} {hz:g}" pos="{-hx + w:g} 0 {hz:g}" rgba="{mw}" {_obj()}/>
      <geom type="box" size="{w:g} {hy:g} {hz:g}" pos="{hx - w:g} 0 {hz:g}" rgba="{mw}" {_obj()}/>
      <geom type="box" size="{hx:g} {w:g} {hz:g}" pos="0 {hy - w:g} {hz:g}" rgba="{mw}" {_obj()}/>
      <body name="microwave_door" pos="{hinge_x - mx:g} {hinge_y - my:g} {hz:g}">
        <joint name="microwave_door" type="hinge" axis="0 0 1" range="-0.05 1.9" damping="0.08" frictionloss="0.02"{limit}/>
        <geom name="microwave_door" type="box" size="{dw / 2:g} 0.005 {hz - 0.004:g}" pos="{-dw / 2:g} 0 0" rgba="{_rgba("microwave_door", door_rgba)}" mass="0.2" {_obj()}/>
        <geom type="box" size="0.006 0.008 0.03" pos="{-dw + 0.02:g} -0.012 0" rgba="{_rgba("handle")}" mass="0.01" {_obj()}/>
      </body>
    </body>
    <body name="button_base" pos="{bx:g} {by:g} 0">
      <geom type="box" size="0.035 0.035 0.015" pos="0 0 0.015" rgba="{_rgba("button_base")}" {_obj()}/>
      <body name="button" pos="0 0 {L.BUTTON_TOP_Z - 0.008:g}">
        <joint name="button" type="slide" axis="0 0 1" range="{-L.BUTTON_TRAVEL_M:g} 0" stiffness="60" damping="1.5" springref="0"/>
        <geom name="button" type="cylinder" size="0.022 0.008" rgba="{_rgba("button")}" mass="0.02" {_obj()}/>
      </body>
    </body>
    <body name="stove" pos="{sx:g} {sy:g} 0">
      <geom type="box" size="0.10 0.09 0.0015" pos="0 0 0.0015" rgba="{_rgba("stove")}" contype="0" conaffinity="0"/>
      <geom type="cylinder" size="0.06 0.0005" pos="0 0 0.0032" rgba="{_rgba("burner")}" contype="0" conaffinity="0"/>
      <geom type="cylinder" size="0.045 0.0006" pos="0 0 0.0035" rgba="{_rgba("stove")}" contype="0" conaffinity="0"/>
    </body>
    <body name="knob_base" pos="{kx:g} {ky:g} 0">
      <geom type="cylinder" size="0.03 0.004" pos="0 0 0.004" rgba="{_rgba("stove")}" contype="0" conaffinity="0"/>
      <body name="knob" pos="0 0 0.008">
        <joint name="knob" type="hinge" axis="0 0 1" range="-0.2 2.2" damping="0.05" frictionloss="0.03"/>
        <geom name="knob" type="cylinder" size="0.018 0.012" pos="0 0 0.012" rgba="{_rgba("knob")}" mass="0.02" {_obj()}/>
        <geom name="knob_lever" type="box" size="0.006 {L.KNOB_LEVER_M / 2:g} 0.012" pos="0 {L.KNOB_LEVER_M / 2:g} 0.014" rgba="{_rgba("knob")}" mass="0.01" {_obj()}/>
      </body>
    </body>"""


# Per OOD variant: table texture (builtin, rgb1, rgb2, repeat), light colour and direction.
# Never warm light: it would turn white surfaces skin-like.
OOD_LOOKS = {
    1: ("checker", C["table_ood"][:3], (0.33, 0.30, 0.42), 8, "0.62 0.66 0.80", "0.3 -0.2 -1"),
    2: ("gradient", C["table_ood2"][:3], (0.50, 0.55, 0.62), 3, "0.85 0.88 0.82", "-0.35 -0.3 -1"),
}


def build_xml(o: SceneOptions) -> str:
    if o.ood and int(o.ood) not in OOD_LOOKS:
        raise ValueError(f"ood must be 0 or one of {sorted(OOD_LOOKS)}, got {o.ood!r}")
    look = OOD_LOOKS.get(int(o.ood))
    light, light_dir = (look[4], look[5]) if look else ("0.75 0.75 0.75", "-0.2 0.1 -1")
    tex = ""
    if look:
        kind, a, b, rep = look[:4]
        tex = (f'<texture name="tablecheck" type="2d" builtin="{kind}" width="64" height="64" '
               f'rgb1="{" ".join(f"{v:g}" for v in a)}" rgb2="{" ".join(f"{v:g}" for v in b)}"/>'
               f'<material name="tablemat" texture="tablecheck" texrepeat="{rep} {rep}"/>')
    table_geom = 'material="tablemat"' if look else f'rgba="{_rgba("table")}"'
    effector = _arm() if o.robot else _hand()
    eff_body = "gripper" if o.robot else "hand"
    welds = "\n".join(f'<weld name="grasp_{n}" body1="{eff_body}" body2="{n}" active="false" solref="0.02 1"/>'
                      for n in GRASPABLE)
    from sim.worlds import world_spec

    if world_spec(o.world).door_graspable:  # holding the handle pins one point of the door to the effector
        welds += f'\n<connect name="{DOOR_GRASP}" body1="{eff_body}" body2="microwave_door" anchor="0 0 0" active="false" solref="0.02 1"/>'
    acts = ""
    if o.robot:
        acts = "<actuator>" + "".join(
            f'<position name="{j}" joint="{j}" kp="{kp}" kv="{kv}"/>' for j, kp, kv in [
                ("waist", 300, 12), ("shoulder", 400, 16), ("elbow", 400, 14), ("forearm_roll", 100, 4),
                ("wrist_angle", 200, 6), ("wrist_rotate", 60, 2), ("finger_left", 200, 8), ("finger_right", 200, 8)]
        ) + "</actuator>"
    cams = "\n".join(camera_xml(c, o.camera_shift_deg, o.axis) for c in CAMERAS)
    bodies = "".join(_block(n) for n in BLOCKS + (OOD_BLOCKS if o.ood else ())) + _pot(o.pot_colour) + _lid() + _carrot()
    return f"""<mujoco model="hand_kitchen">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{PHYSICS_DT_S:g}" integrator="implicitfast"/>
  <visual>
    <global offwidth="{o.image_size}" offheight="{o.image_size}"/>
    <quality shadowsize="0" offsamples="0" numslices="12" numstacks="6" numquads="1"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0 0 0"/>
    <map znear="0.02" zfar="6"/>
  </visual>
  <default><joint armature="0.01" damping="0.05"/><geom friction="0.9 0.01 0.001" solref="0.01 1"/></default>
  <asset>{tex}</asset>
  <worldbody>
    <light directional="true" pos="0.3 0.2 2" dir="{light_dir}" diffuse="{light}" specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="box" size="3 3 0.01" pos="0 0 -0.76" rgba="{_rgba("floor")}" contype="0" conaffinity="0"/>
    <geom name="table" type="box" size="0.8 0.7 0.02" pos="0 0.3 -0.02" {table_geom} contype="4" conaffinity="1"/>
    {cams}
    {_fixtures(world_spec(o.world).door_graspable, world_spec(o.world).door_rgba)}
    {effector}
    {bodies}
  </worldbody>
  <contact><exclude body1="button_base" body2="button"/><exclude body1="microwave" body2="microwave_door"/></contact>
  <equality>{welds}</equality>
  {acts}
</mujoco>"""

