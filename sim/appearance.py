"""Colours and names the trackers may rely on (an offline pointer can find these by colour).

Rules kept by the scene (tested in ``tests/sim/test_scene.py``):

- The gripper carries one small sphere ``gripper_marker``, bright orange. Nothing else in the
  scene is orange (the "carrot" is magenta on purpose). Its centre is the gripper's ground-truth
  point; its projection is ``px/<camera>`` in play logs.
- The hand (hand demos only) is skin-coloured: palm, fingers and thumb. Nothing else is. Its
  ground-truth point is the centre of the back of the hand (site ``hand_point``, on top of the
  palm, which is what the cameras see).
"""
from __future__ import annotations

RGBA = tuple[float, float, float, float]

GRIPPER_MARKER_GEOM = "gripper_marker"
GRIPPER_MARKER_RADIUS_M = 0.012
GRIPPER_MARKER_RGBA: RGBA = (1.0, 0.45, 0.0, 1.0)

HAND_SKIN_RGBA: RGBA = (0.90, 0.70, 0.55, 1.0)
HAND_PALM_GEOM = "hand_palm"  # the back of the hand faces the cameras
HAND_POINT_SITE = "hand_point"  # centre of the palm's top face
HAND_GEOM_PREFIX = "hand_"  # every skin-coloured geom's name starts with this

# Tracked point per log kind: (kind of MuJoCo object, name).
TRACKED_POINT = {"play": ("geom", GRIPPER_MARKER_GEOM), "hand": ("site", HAND_POINT_SITE)}

# Everything else (none orange, none skin-coloured).
OBJECT_RGBA: dict[str, RGBA] = {
    "table": (0.42, 0.47, 0.52, 1.0),
    "table_ood": (0.25, 0.45, 0.30, 1.0),  # dev OOD scene (tuning)
    "table_ood2": (0.22, 0.26, 0.40, 1.0),  # test OOD scene (reporting): blue-grey gradient tiles
    "floor": (0.20, 0.20, 0.22, 1.0),
    "arm": (0.12, 0.12, 0.14, 1.0),
    "arm_joint": (0.30, 0.30, 0.34, 1.0),
    "green_block": (0.10, 0.75, 0.20, 1.0),
    "red_block": (0.80, 0.08, 0.10, 1.0),
    "blue_block": (0.10, 0.25, 0.85, 1.0),
    "purple_block": (0.55, 0.20, 0.75, 1.0),  # OOD distractor
    "cyan_block": (0.10, 0.75, 0.80, 1.0),  # OOD distractor
    "carrot": (0.85, 0.20, 0.55, 1.0),  # magenta, so that orange stays unique to the marker
    "carrot_leaf": (0.15, 0.55, 0.15, 1.0),
    "pot": (0.45, 0.47, 0.52, 1.0),
    "lid": (0.20, 0.22, 0.45, 1.0),
    "handle": (0.05, 0.05, 0.05, 1.0),
    "stove": (0.08, 0.08, 0.08, 1.0),
    "burner": (0.55, 0.05, 0.05, 1.0),
    "knob": (0.85, 0.85, 0.85, 1.0),
    "button_base": (0.35, 0.35, 0.38, 1.0),
    "button": (0.95, 0.90, 0.10, 1.0),
    "microwave": (0.88, 0.88, 0.90, 1.0),
    "microwave_door": (0.15, 0.15, 0.18, 1.0),
    "sleeve": (0.20, 0.30, 0.55, 1.0),  # the demonstrator's sleeve, above the wrist
}

# A door the policy's colour keypoints can see, tried in the affordances world and not adopted (issue
# 26; WorldSpec.door_rgba). The dark door (value 0.18) is below every colour bin's brightness floor:
# from the first frame's colour features a ridge probe gives the door's angle no better than the mean
# (7.5 deg error); with this door, to 0.7 deg (experiments/linear_probe.py --target door). Aqua (hue
# 170 deg) is in a keypoint hue bin (150-180) and a goal-cue bin (160-180) no affordances object uses,
# clear of the sleeve's masked blues and of the yellow button's JPEG shade. Bases trained on that
# world still grasp the handle at one place whatever its angle (experiments/diag_grouped_rollout.out).
DOOR_AQUA: RGBA = (0.10, 0.80, 0.68, 1.0)

# The pot's look ([sim] pot_colour, SceneOptions.pot_colour; issue 27). "grey" (every stored log) is
# nearly the table's colour and outside every colour bin (saturation 0.13): the colour pointer, the
# goal cue and the policy's colour keypoints cannot see it. "teal" is a hue no kitchen object has
# (156 degrees: between the green block's 129 and the OOD cyan's 183).
POT_COLOURS: dict[str, RGBA] = {"grey": OBJECT_RGBA["pot"], "teal": (0.10, 0.60, 0.40, 1.0)}
