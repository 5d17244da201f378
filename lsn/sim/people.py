"""Articulated simulated people: body shapes, poses, and small groups.

A person is a chain of closed primitives (capsules for the limbs, superellipsoids
for pelvis, abdomen, chest, head, hands and feet) laid on a skeleton whose
segment lengths follow standard anthropometric proportions of body height H
(Drillis & Contini): hip joint 0.53 H, knee 0.285 H, ankle 0.039 H, shoulder
0.818 H, chin 0.87 H; thigh 0.245 H, shank 0.246 H, upper arm 0.186 H, forearm
0.146 H, hand 0.108 H, foot 0.152 H. Girths are those of adults (calf diameter
about 12 cm, thigh 17 cm, hips 35 cm wide), scaled by build and widened by
clothing, so that a leg cut by a laser at 25-30 cm is 11-17 cm wide as in the real
leg-tracker scans; trouser legs hang straight from the calf down to the hem.

Body frame: x forward (the facing direction), y to the person's left, z up,
origin on the floor below the hip centre. :func:`make_person` places that frame
at ``position`` turned by ``yaw``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsn.errors import InputError
from lsn.sim import geometry as g
from lsn.sim.scene import Mesh, ObjectClass, PersonTruth, SceneObject

__all__ = [
    "ARM_POSITIONS",
    "CLOTHING",
    "HAIR",
    "POSES",
    "SITTING_ARMS",
    "BodyShape",
    "default_gait_amplitude",
    "make_person",
    "move_person",
    "place_group",
    "random_pose_kwargs",
    "sample_body",
    "stride_length",
]

POSES = ("standing", "walking", "running", "sitting", "bending", "crouching", "carrying")
"""Pose names understood by :func:`make_person` (and written to ``PersonTruth.pose``)."""

ARM_POSITIONS = ("down", "crossed", "hips", "raised", "phone")
"""Arm positions of a standing person."""

SITTING_ARMS = ("lap", "desk", "crossed", "phone")
"""Arm positions of a sitting person: hands on the thighs, forearms on a desk or table in front, crossed, phone."""

HAIR = ("short", "long", "bun")
"""Hair styles."""

CLOTHING = ("trousers", "skirt", "dress", "coat")
"""Clothing: trousers (legs widened), skirt and dress (a cone from the waist over the legs), long coat."""


@dataclass(frozen=True)
class BodyShape:
    """The shape of one simulated person.

    Attributes
    ----------
    height : float
        Standing body height (m), top of the head above the floor; 1.0-2.2 accepted.
    build : float
        0 = slim .. 1 = heavy; scales girths (limbs by 0.86-1.14, trunk by 0.85-1.25, plus a belly).
    sex : str
        "female" (narrower shoulders, wider hips) or "male".
    clothing : str
        One of :data:`CLOTHING`.
    hem : float
        Length of a skirt, dress or coat: 0 = just above the knee .. 1 = mid-calf (dress, coat) or below.
    hair : str
        One of :data:`HAIR`: "short" (the head only), "long" (a mass of hair down the back to the
        shoulder blades) or "bun" (a knot at the back of the head).
    loose : float
        Fit of trousers: 0 = tight (legs 0.4 cm wider than bare) .. 1 = wide (2 cm); 0.5 = 1.2 cm.
    """

    height: float = 1.75
    build: float = 0.5
    sex: str = "male"
    clothing: str = "trousers"
    hem: float = 0.5
    hair: str = "short"
    loose: float = 0.5

    def __post_init__(self) -> None:
        if not 1.0 <= self.height <= 2.2:
            raise InputError(f"BodyShape.height must be 1.0-2.2 m, got {self.height}")
        if not 0.0 <= self.build <= 1.0:
            raise InputError(f"BodyShape.build must be in [0, 1], got {self.build}")
        if self.sex not in ("female", "male"):
            raise InputError(f"BodyShape.sex must be 'female' or 'male', got {self.sex!r}")
        if self.clothing not in CLOTHING:
            raise InputError(f"BodyShape.clothing must be one of {CLOTHING}, got {self.clothing!r}")
        if not 0.0 <= self.hem <= 1.0:
            raise InputError(f"BodyShape.hem must be in [0, 1], got {self.hem}")
        if not 0.0 <= self.loose <= 1.0:
            raise InputError(f"BodyShape.loose must be in [0, 1], got {self.loose}")
        if self.hair not in HAIR:
            raise InputError(f"BodyShape.hair must be one of {HAIR}, got {self.hair!r}")


def sample_body(rng: np.random.Generator, *, height_range: tuple[float, float] = (1.50, 1.95),
                clothing: str | None = None) -> BodyShape:
    """A random adult: sex 50/50, height ~ N(1.78, 0.07) (men) / N(1.65, 0.065) (women) clipped to ``height_range``.

    Build ~ Beta(2, 2); clothing (unless given) for women trousers 50 %, skirt
    20 %, dress 15 %, coat 15 %, for men trousers 85 %, coat 15 %.
    """
    lo, hi = height_range
    if not (1.0 <= lo <= hi <= 2.2):
        raise InputError(f"sample_body: height_range must satisfy 1.0 <= lo <= hi <= 2.2, got {height_range}")
    if clothing is not None and clothing not in CLOTHING:
        raise InputError(f"sample_body: clothing must be one of {CLOTHING}, got {clothing!r}")
    sex = "female" if rng.random() < 0.5 else "male"
    mean, sd = (1.65, 0.065) if sex == "female" else (1.78, 0.07)
    height = float(np.clip(rng.normal(mean, sd), lo, hi))
    build = float(rng.beta(2.0, 2.0))
    if clothing is None:
        if sex == "female":
            clothing = str(rng.choice(CLOTHING, p=[0.5, 0.2, 0.15, 0.15]))
        else:
            clothing = "coat" if rng.random() < 0.15 else "trousers"
    if sex == "female":
        hair = str(rng.choice(HAIR, p=[0.35, 0.5, 0.15]))
    else:
        hair = "long" if rng.random() < 0.05 else "short"
    return BodyShape(height=height, build=build, sex=sex, clothing=clothing, hem=float(rng.random()), hair=hair,
                     loose=float(rng.beta(2.0, 2.0)))


# ----------------------------------------------------------------------------- dimensions


@dataclass(frozen=True)
class _Dims:
    """Segment lengths and radii (m) derived from a BodyShape."""

    h: float
    ankle_h: float
    shin: float
    thigh: float
    hip_half: float  # half distance between hip joints
    shoulder_half: float  # half distance between shoulder joints
    shoulder_z: float  # hip centre -> shoulder joint, along the trunk
    neck_z: float  # hip centre -> neck joint (C7)
    upper_arm: float
    forearm: float
    hand: float
    foot: float
    heel: float
    r_thigh: tuple[float, float]
    r_knee: float
    r_calf: float
    r_ankle: float
    r_upper_arm: tuple[float, float]
    r_forearm: tuple[float, float]
    hand_radii: tuple[float, float, float]  # thickness, width, half length
    foot_radii: tuple[float, float, float]  # half length, half width, half height
    pelvis: tuple[float, float, float]  # half depth, half width, half height
    abdomen: tuple[float, float, float]
    chest: tuple[float, float, float]
    r_shoulder: float
    r_neck: float
    head: tuple[float, float, float]  # half depth, half width, half height


def _dims(shape: BodyShape) -> _Dims:
    h = shape.height
    s = (h / 1.75) ** 0.5  # girths grow more slowly than height
    lg = s * (0.86 + 0.28 * shape.build)
    tg = s * (0.85 + 0.40 * shape.build)
    belly = 0.05 * shape.build**2
    female = shape.sex == "female"
    shf = 0.91 if female else 1.0
    hpf = 1.05 if female else 0.96
    cl = shape.clothing
    trousers = 0.004 + 0.016 * shape.loose
    leg_add = {"trousers": trousers, "skirt": 0.003, "dress": 0.003, "coat": trousers}[cl]
    # trouser legs hang from the knee as a straight tube down to the hem instead of following the calf and
    # ankle: real leg-tracker legs at 0.5-2 m are 14-18 cm wide (results/sim_realism)
    tube = (0.063 + 0.012 * shape.loose) * lg if cl in ("trousers", "coat") else 0.0
    trunk_add = {"trousers": 0.01, "skirt": 0.01, "dress": 0.008, "coat": 0.03}[cl]
    arm_add = 0.015 if cl == "coat" else 0.006
    shoe = 0.008
    return _Dims(
        h=h,
        ankle_h=0.039 * h,
        shin=0.246 * h,
        thigh=0.245 * h,
        hip_half=0.05 * h * hpf,
        shoulder_half=0.105 * h * shf,
        shoulder_z=0.288 * h,
        neck_z=0.30 * h,
        upper_arm=0.186 * h,
        forearm=0.146 * h,
        hand=0.108 * h,
        foot=0.152 * h,
        heel=0.028 * h,
        r_thigh=(0.085 * lg * hpf + leg_add + 0.003, 0.056 * lg + leg_add),
        r_knee=0.050 * lg + leg_add,
        r_calf=max(0.058 * lg + leg_add, tube),
        r_ankle=max(0.034 * lg + leg_add, tube),
        r_upper_arm=(0.047 * lg + arm_add, 0.038 * lg + arm_add),
        r_forearm=(0.036 * lg + arm_add, 0.026 * lg + arm_add * 0.7),
        hand_radii=(0.016 * s, 0.042 * s, 0.5 * 0.108 * h * 0.92),
        foot_radii=(0.5 * 0.152 * h + shoe, 0.03 * h * s + shoe, 0.6 * 0.039 * h),
        pelvis=(0.105 * tg + trunk_add, 0.175 * tg * hpf + trunk_add, 0.075 * h),
        abdomen=(0.100 * tg + belly + trunk_add, 0.145 * tg + 0.5 * belly + trunk_add, 0.065 * h),
        chest=(0.112 * tg + 0.5 * belly + trunk_add, 0.165 * tg * shf + trunk_add, 0.095 * h),
        r_shoulder=0.055 * tg + trunk_add,
        r_neck=0.055 * lg,
        head=(0.057 * h, 0.044 * h, 0.065 * h),
    )


def stride_length(shape: BodyShape, pose: str = "walking") -> float:
    """Distance (m) covered in one gait cycle (two steps) at full amplitude: 0.8 H walking, 1.35 H running."""
    return (1.35 if pose == "running" else 0.8) * shape.height


def default_gait_amplitude(pose: str) -> float:
    """Gait amplitude used when :func:`make_person` gets none: 1 for walking/running, 0.7 carrying, 0 otherwise."""
    return {"walking": 1.0, "running": 1.0, "carrying": 0.7}.get(pose, 0.0)


# ----------------------------------------------------------------------------- pose


@dataclass
class _Leg:
    hip_flex: float  # rad, thigh forward from the vertical
    knee_flex: float  # rad, shin back relative to the thigh
    abduction: float  # rad, thigh out to the side
    foot_pitch: float  # rad, toe up relative to the floor (world pitch)


@dataclass
class _Arm:
    upper: np.ndarray  # unit direction shoulder -> elbow (trunk frame, or world when world=True)
    forearm: np.ndarray  # unit direction elbow -> wrist
    hand: np.ndarray  # unit direction wrist -> finger tips
    world: bool = False


@dataclass
class _Pose:
    legs: tuple[_Leg, _Leg]  # (left, right)
    arms: tuple[_Arm, _Arm]  # (left, right)
    trunk_pitch: float = 0.0  # rad, forward lean of the trunk about the hip axis
    pelvis_pitch: float = 0.0  # rad
    head_pitch: float = 0.0  # rad, forward (down) relative to the trunk
    lift: float = 0.0  # m above the floor contact (running flight)
    grounded: bool = True  # shift vertically so that the lowest foot point touches the floor
    hip_z: float | None = None  # hip-centre height when not grounded (sitting)


def _unit(*v: float) -> np.ndarray:
    a = np.array(v, dtype=np.float64)
    return a / np.linalg.norm(a)


def _wrap(x: float) -> float:
    return (x + 0.5) % 1.0 - 0.5


def _bump(phase: float, centre: float, width: float) -> float:
    """Periodic Gaussian bump in gait phase (period 1)."""
    d = _wrap(phase - centre)
    return float(np.exp(-0.5 * (d / width) ** 2))


def _sagittal(angle: float, side: float, lateral: float = 0.0) -> np.ndarray:
    """Unit direction 'angle' forward of straight down, with a lateral tilt to the person's ``side``."""
    return _unit(np.sin(angle), side * np.sin(lateral), -np.cos(angle))


def _arm_swing(alpha: float, elbow: float, side: float) -> _Arm:
    up = _sagittal(alpha, side, np.radians(6))
    fo = _sagittal(alpha + elbow, side, np.radians(3))
    return _Arm(up, fo, fo)


def _arm_preset(name: str, side: float) -> _Arm:
    """Arm directions (trunk frame) for a standing arm position; ``side`` +1 left, -1 right."""
    if name == "down":
        return _Arm(_unit(0.02, side * 0.12, -1.0), _unit(0.15, side * 0.05, -1.0), _unit(0.15, side * 0.02, -1.0))
    if name == "crossed":
        fo = _unit(0.45, -side, 0.28) if side > 0 else _unit(0.55, -side, 0.14)
        return _Arm(_unit(0.25, side * 0.18, -1.0), fo, fo)
    if name == "hips":
        return _Arm(_unit(-0.25, side * 0.75, -1.0), _unit(0.35, -side * 0.55, -0.6), _unit(0.1, -side * 0.2, -1.0))
    if name == "raised":
        if side < 0:
            return _Arm(_unit(0.15, -0.35, 1.0), _unit(0.05, -0.05, 1.0), _unit(0.0, 0.0, 1.0))
        return _arm_preset("down", side)
    if name == "phone":
        if side < 0:
            fo = _unit(1.0, 0.3, 0.8)
            return _Arm(_unit(0.15, -0.15, -1.0), fo, _unit(1.0, 0.2, 0.9))
        return _arm_preset("down", side)
    raise InputError(f"arms must be one of {ARM_POSITIONS}, got {name!r}")


def _gait(phase: float, amp: float, running: bool) -> tuple[tuple[_Leg, _Leg], tuple[_Arm, _Arm], float, float]:
    """Legs, arms, trunk lean and flight lift for gait ``phase`` (0 = right heel strike)."""
    legs = []
    arms = []
    for side, ph in ((1.0, phase + 0.5), (-1.0, phase)):
        ph = ph % 1.0
        if running:
            hip = np.radians(20 + 30 * np.cos(2 * np.pi * ph)) * amp
            knee = np.radians(20 + 20 * _bump(ph, 0.12, 0.07) + 70 * _bump(ph, 0.70, 0.12)) * max(amp, 0.3)
            foot = np.radians(15 * _bump(ph, 0.0, 0.05) - 30 * _bump(ph, 0.42, 0.06))
        else:
            hip = np.radians(10 + 22 * np.cos(2 * np.pi * ph)) * amp
            knee = np.radians(5 + 13 * _bump(ph, 0.13, 0.07) + 55 * _bump(ph, 0.71, 0.11)) * amp
            foot = np.radians(18 * _bump(ph, 0.0, 0.05) - 35 * _bump(ph, 0.58, 0.06) + 8 * _bump(ph, 0.85, 0.08)) * amp
        legs.append(_Leg(hip, knee, np.radians(2.5), foot))
        # the arm swings against the leg of the same side
        if running:
            alpha = np.radians(-8 - 35 * np.cos(2 * np.pi * ph)) * amp
            arms.append(_arm_swing(alpha, np.radians(85), side))
        else:
            alpha = np.radians(-18 * np.cos(2 * np.pi * ph)) * amp
            arms.append(_arm_swing(alpha, np.radians(18) + 0.4 * max(alpha, 0.0), side))
    lean = np.radians(10 if running else 3) * min(amp, 1.0)
    lift = 0.05 * (_bump(phase, 0.42, 0.05) + _bump(phase, 0.92, 0.05)) * amp if running else 0.0
    return (legs[0], legs[1]), (arms[0], arms[1]), float(lean), float(lift)


def _carry_arms(d: _Dims, width: float, lift_z: float) -> tuple[_Arm, _Arm]:
    """Arms (trunk frame) holding a box of ``width`` in front, wrists ``lift_z`` above the elbow."""
    arms = []
    for side in (1.0, -1.0):
        up = _unit(0.45, side * 0.10, -1.0)
        elbow = np.array([0.0, side * d.shoulder_half, d.shoulder_z]) + d.upper_arm * up
        dy = side * (width / 2 + d.hand_radii[0]) - elbow[1]
        dz = lift_z
        dx = np.sqrt(max(d.forearm**2 - dy**2 - dz**2, 1e-4))
        fo = _unit(dx, dy, dz)
        arms.append(_Arm(up, fo, _unit(1.0, 0.0, 0.1)))
    return arms[0], arms[1]


def _make_pose(pose: str, d: _Dims, *, phase: float, seat_height: float | None, arms: str | None,
               gait_amplitude: float | None, bend: float | None, carried_width: float,
               rng: np.random.Generator | None) -> _Pose:
    def jitter(scale_deg: float) -> float:
        return float(np.radians(rng.normal(0.0, scale_deg))) if rng is not None else 0.0

    amp = default_gait_amplitude(pose) if gait_amplitude is None else float(gait_amplitude)
    if pose == "standing":
        legs = (_Leg(0.0, 0.0, np.radians(3) + jitter(1.5), 0.0), _Leg(0.0, 0.0, np.radians(3) + jitter(1.5), 0.0))
        if rng is not None and rng.random() < 0.4:
            # weight on one leg: the other knee relaxed, its heel a little up
            relaxed = legs[int(rng.integers(2))]
            bend = float(np.radians(rng.uniform(4.0, 12.0)))
            relaxed.hip_flex, relaxed.knee_flex, relaxed.foot_pitch = bend, 2 * bend, -bend
        name = arms or "down"
        p = _Pose(legs, (_arm_preset(name, 1.0), _arm_preset(name, -1.0)), head_pitch=jitter(5))
        if name == "phone":
            p.head_pitch = np.radians(25) + jitter(5)
        return p
    if pose in ("walking", "running", "carrying"):
        legs, arm_pair, lean, lift = _gait(phase, amp, pose == "running")
        p = _Pose(legs, arm_pair, trunk_pitch=lean + jitter(1.5), head_pitch=jitter(4), lift=lift)
        if pose == "carrying":
            p.arms = _carry_arms(d, carried_width, 0.03)
            p.trunk_pitch = np.radians(-3) + jitter(1.5)  # lean back against the load
        return p
    if pose == "sitting":
        seat = 0.45 if seat_height is None else float(seat_height)
        if not 0.15 <= seat <= 1.0:
            raise InputError(f"seat_height must be 0.15-1.0 m, got {seat}")
        hip_z = seat + d.r_thigh[0]
        # the thighs slope down to knees at a height where the shins, a little forward, reach the floor;
        # the soft thigh may press 5 cm into the seat edge; a short person on a high seat lets the feet hang
        knee_z = float(np.clip(d.ankle_h + d.shin * np.cos(np.radians(8)), seat + d.r_thigh[1] - 0.05, hip_z))
        hip = np.radians(90) - np.arcsin((hip_z - knee_z) / d.thigh) + jitter(2)
        drop = hip_z - d.thigh * np.cos(hip) - d.ankle_h  # knee above the ankle once the thigh angle is set
        shin_fwd = np.arccos(drop / d.shin) if drop < d.shin else abs(jitter(3))
        knee = hip - shin_fwd
        legs = (_Leg(hip, knee, np.radians(6), 0.0), _Leg(hip, knee, np.radians(6), 0.0))
        name = arms or "lap"
        trunk = np.radians(-3) + jitter(3)
        head = jitter(5)
        if name == "lap":
            pair = (_Arm(_unit(0.25, 0.1, -1.0), _unit(1.0, 0.0, -0.25), _unit(1.0, 0.0, -0.3), world=True),
                    _Arm(_unit(0.25, -0.1, -1.0), _unit(1.0, 0.0, -0.25), _unit(1.0, 0.0, -0.3), world=True))
        elif name == "desk":
            # leaning a little forward, forearms flat on a table top in front (about 0.27 m above the seat)
            trunk = np.radians(8) + jitter(3)
            pair = (_Arm(_unit(0.45, 0.12, -1.0), _unit(1.0, -0.25, 0.03), _unit(1.0, -0.1, 0.0), world=True),
                    _Arm(_unit(0.45, -0.12, -1.0), _unit(1.0, 0.25, 0.03), _unit(1.0, 0.1, 0.0), world=True))
        elif name == "crossed":
            pair = (_arm_preset("crossed", 1.0), _arm_preset("crossed", -1.0))
        elif name == "phone":
            pair = (_Arm(_unit(0.25, 0.1, -1.0), _unit(1.0, 0.0, -0.25), _unit(1.0, 0.0, -0.3), world=True),
                    _arm_preset("phone", -1.0))
            head = np.radians(25) + jitter(5)
        else:
            raise InputError(f"arms of a sitting person must be one of {SITTING_ARMS}, got {name!r}")
        return _Pose(legs, pair, trunk_pitch=trunk, pelvis_pitch=np.radians(-10), head_pitch=head, grounded=False,
                     hip_z=hip_z)
    if pose == "bending":
        b = np.radians(70) if bend is None else float(bend)
        if not 0.0 <= b <= np.radians(100):
            raise InputError(f"bend must be 0-100 deg (in rad), got {b}")
        legs = (_Leg(np.radians(-6), np.radians(12), np.radians(4), 0.0),
                _Leg(np.radians(-6), np.radians(12), np.radians(4), 0.0))
        hang_l = _Arm(_unit(0.12, 0.12, -1.0), _unit(0.2, 0.05, -1.0), _unit(0.2, 0.0, -1.0), world=True)
        hang_r = _Arm(_unit(0.12, -0.12, -1.0), _unit(0.2, -0.05, -1.0), _unit(0.2, 0.0, -1.0), world=True)
        return _Pose(legs, (hang_l, hang_r), trunk_pitch=b + jitter(4), pelvis_pitch=0.5 * b,
                     head_pitch=-0.45 * b + jitter(5))
    if pose == "crouching":
        hip = np.radians(108) + jitter(4)
        knee = np.radians(140) + jitter(4)
        legs = (_Leg(hip, knee, np.radians(14), np.radians(-18)), _Leg(hip, knee, np.radians(14), np.radians(-18)))
        fw_l = _Arm(_unit(0.6, 0.2, -0.75), _unit(0.9, -0.05, -0.35), _unit(0.8, 0.0, -0.6), world=True)
        fw_r = _Arm(_unit(0.6, -0.2, -0.75), _unit(0.9, 0.05, -0.35), _unit(0.8, 0.0, -0.6), world=True)
        return _Pose(legs, (fw_l, fw_r), trunk_pitch=np.radians(38) + jitter(4), pelvis_pitch=np.radians(30),
                     head_pitch=np.radians(-25) + jitter(5))
    raise InputError(f"pose must be one of {POSES}, got {pose!r}")


# ----------------------------------------------------------------------------- meshes


def _hand_rotation(direction: np.ndarray, side: float) -> np.ndarray:
    """Rotation whose z axis is ``direction`` and x axis (palm normal) points to the body side as far as possible."""
    lateral = np.array([0.0, side, 0.0])
    x = lateral - direction * np.dot(lateral, direction)
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0.0, 0.0, 1.0]) - direction * direction[2]
    x /= np.linalg.norm(x)
    y = np.cross(direction, x)
    return np.stack([x, y, direction], axis=1)


def _skirt(d: _Dims, shape: BodyShape, top: np.ndarray, lateral: np.ndarray, legs: list[tuple[np.ndarray, np.ndarray, float]],
           knees: np.ndarray, top_radii: tuple[float, float]) -> Mesh:
    """A cone-like elliptic frustum from ``top`` (the waist) over the thighs, wide enough to hold the legs inside."""
    extra = {"skirt": 0.02 + 0.10 * shape.hem, "dress": 0.10 + 0.18 * shape.hem, "coat": 0.08 + 0.18 * shape.hem}
    axis = knees.mean(axis=0) - top
    length_to_knee = np.linalg.norm(axis)
    a = axis / length_to_knee
    length = length_to_knee + extra[shape.clothing] * d.h / 1.75
    u = lateral - a * np.dot(lateral, a)
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    if a[2] > -0.8:
        # thighs far from vertical (sitting, crouching): the cloth lies on the thighs and ends at the knees
        half_gap = 0.5 * abs(np.dot(knees[0] - knees[1], u))
        return g.elliptic_frustum(top, top + (length_to_knee + 0.04) * a, top_radii,
                                  (half_gap + d.r_knee + 0.03, d.r_knee + 0.03), lateral, segments=16)
    need_u, need_v = top_radii[0], top_radii[1]
    for p0, p1, r in legs:
        for t in np.linspace(0.0, 1.0, 9):
            q = p0 + t * (p1 - p0) - top
            s = np.dot(q, a)
            if s < 0.25 * length or s > length:
                continue
            frac = length / s  # the cone radius grows linearly: scale the need at s to the hem
            need_u = max(need_u, top_radii[0] + ((abs(np.dot(q, u)) + r + 0.02) - top_radii[0]) * frac)
            need_v = max(need_v, top_radii[1] + ((abs(np.dot(q, v)) + r + 0.02) - top_radii[1]) * frac)
    bottom = (min(need_u, 0.45), min(need_v, 0.45))
    return g.elliptic_frustum(top, top + length * a, top_radii, bottom, lateral, segments=16)


def _body(d: _Dims, shape: BodyShape, p: _Pose) -> tuple[list[Mesh], Mesh, dict[str, np.ndarray]]:
    """Meshes of the body in the body frame (hip centre at z = 0 before grounding) and key joints."""
    parts: list[Mesh] = []
    caps: list[tuple[np.ndarray, np.ndarray, float, float]] = []  # limb capsules, built together at the end
    rt = g.rot_y(p.trunk_pitch)
    hipc = np.zeros(3)
    joints: dict[str, np.ndarray] = {}

    # legs: hip -> knee -> calf -> ankle -> foot
    feet: list[Mesh] = []
    leg_segments: list[tuple[np.ndarray, np.ndarray, float]] = []
    knees = []
    for side, leg, key in ((1.0, p.legs[0], "left"), (-1.0, p.legs[1], "right")):
        hip = hipc + np.array([0.0, side * d.hip_half, 0.0])
        knee = hip + d.thigh * _sagittal(leg.hip_flex, side, leg.abduction)
        shin_dir = _sagittal(leg.hip_flex - leg.knee_flex, side, 0.5 * leg.abduction)
        calf = knee + 0.3 * d.shin * shin_dir
        ankle = knee + d.shin * shin_dir
        # a wide trouser hem ends a little above the ankle joint, its rounded end clear of the floor
        hem = ankle - max(0.0, d.r_ankle + 0.01 - d.ankle_h) * shin_dir
        caps += [(hip, knee, d.r_thigh[0], d.r_thigh[1]), (knee, calf, d.r_knee, d.r_calf),
                 (calf, hem, d.r_calf, d.r_ankle)]
        rf = g.rot_z(side * np.radians(7)) @ g.rot_y(-leg.foot_pitch)
        fx, fy, fz = d.foot_radii
        centre = ankle + rf @ np.array([fx - d.heel - 0.01, 0.0, -d.ankle_h + fz])
        foot = g.superellipsoid(centre, (fx, fy, fz), rf, exponent=0.8, vertical_exponent=0.7, segments=10, rings=5)
        feet.append(foot)
        parts.append(foot)
        leg_segments += [(hip, knee, d.r_thigh[0]), (knee, ankle, d.r_calf)]
        knees.append(knee)
        joints[f"{key}_knee"] = knee
        joints[f"{key}_ankle"] = ankle

    # trunk: pelvis, abdomen, chest, shoulder girdle, neck, head
    rp = g.rot_y(p.pelvis_pitch)
    parts.append(g.superellipsoid(hipc + rp @ np.array([-0.01, 0.0, 0.015 * d.h]), d.pelvis, rp, exponent=0.8,
                                  vertical_exponent=0.85, segments=16, rings=8))
    ra = g.rot_y(0.5 * (p.pelvis_pitch + p.trunk_pitch))
    parts.append(g.superellipsoid(hipc + ra @ np.array([0.005, 0.0, 0.10 * d.h]), d.abdomen, ra, exponent=0.85,
                                  segments=16, rings=8))
    parts.append(g.superellipsoid(hipc + rt @ np.array([0.0, 0.0, 0.20 * d.h]), d.chest, rt, exponent=0.75,
                                  vertical_exponent=0.85, segments=16, rings=8))
    sh_l = hipc + rt @ np.array([0.0, d.shoulder_half, d.shoulder_z])
    sh_r = hipc + rt @ np.array([0.0, -d.shoulder_half, d.shoulder_z])
    girdle_l = hipc + rt @ np.array([0.0, d.shoulder_half - 0.035, d.shoulder_z - 0.01])
    girdle_r = hipc + rt @ np.array([0.0, -(d.shoulder_half - 0.035), d.shoulder_z - 0.01])
    caps.append((girdle_r, girdle_l, d.r_shoulder, d.r_shoulder))
    neck_base = hipc + rt @ np.array([0.0, 0.0, d.shoulder_z - 0.02 * d.h])
    neck = hipc + rt @ np.array([0.0, 0.0, d.neck_z])
    rh = rt @ g.rot_y(p.head_pitch)
    head_centre = neck + rh @ np.array([0.012 * d.h, 0.0, 0.105 * d.h])
    caps.append((neck_base, neck + rh @ np.array([0.0, 0.0, 0.04 * d.h]), d.r_neck, d.r_neck))
    head = g.ellipsoid(head_centre, d.head, rh, segments=14, rings=8)
    parts.append(head)
    if shape.hair == "long":
        # from the crown down the back of the neck to the shoulder blades
        parts.append(g.ellipsoid(head_centre + rh @ np.array([-0.8 * d.head[0], 0.0, -0.09 * d.h]),
                                 (0.023 * d.h, 0.85 * d.head[1], 0.085 * d.h), rh, segments=10, rings=5))
    elif shape.hair == "bun":
        parts.append(g.sphere(head_centre + rh @ np.array([-1.0 * d.head[0], 0.0, 0.15 * d.head[2]]), 0.045,
                              segments=8, rings=4))

    # arms
    for side, arm, sh, key in ((1.0, p.arms[0], sh_l, "left"), (-1.0, p.arms[1], sh_r, "right")):
        ru = np.eye(3) if arm.world else rt
        elbow = sh + d.upper_arm * (ru @ arm.upper)
        wrist = elbow + d.forearm * (ru @ arm.forearm)
        hand_dir = ru @ arm.hand
        caps += [(sh, elbow, *d.r_upper_arm), (elbow, wrist, *d.r_forearm)]
        rhand = _hand_rotation(hand_dir, side)
        hand_centre = wrist + (d.hand_radii[2] - 0.01) * hand_dir
        parts.append(g.ellipsoid(hand_centre, d.hand_radii, rhand, segments=8, rings=4))
        joints[f"{key}_wrist"] = wrist
        joints[f"{key}_hand"] = hand_centre
        joints[f"{key}_palm"] = rhand[:, 0]
        joints[f"{key}_hand_dir"] = hand_dir

    # clothing over the legs
    if shape.clothing in ("skirt", "dress", "coat"):
        sitting_like = p.legs[0].hip_flex > np.radians(60)
        waist = hipc + (np.zeros(3) if sitting_like else ra @ np.array([0.0, 0.0, 0.07 * d.h]))
        top_radii = (d.pelvis[1] + 0.01, d.pelvis[0] + 0.01)
        if shape.clothing == "coat":
            top_radii = (d.abdomen[1] + 0.01, d.abdomen[0] + 0.01)
        parts.append(_skirt(d, shape, waist, rt @ np.array([0.0, 1.0, 0.0]), leg_segments, np.array(knees), top_radii))

    parts.append(g.capsules(np.array([c[0] for c in caps]), np.array([c[1] for c in caps]),
                            np.array([c[2] for c in caps]), np.array([c[3] for c in caps]), segments=10, cap_rings=3))
    joints["hip"] = hipc
    joints["head_top"] = head_centre + rh[:, 2] * d.head[2]
    joints["trunk_forward"] = rt[:, 0]
    return parts, head, {**joints, "feet_min": np.array([min(f.vertices[:, 2].min() for f in feet)])}


def make_person(
    person_id: int,
    shape: BodyShape,
    pose: str,
    position: np.ndarray | tuple[float, float],
    yaw: float,
    *,
    phase: float = 0.0,
    seat_height: float | None = None,
    arms: str | None = None,
    gait_amplitude: float | None = None,
    bend: float | None = None,
    carried_size: tuple[float, float, float] = (0.30, 0.40, 0.30),
    rng: np.random.Generator | None = None,
) -> tuple[list[SceneObject], PersonTruth]:
    """One person in the world: their surface (and what they carry) plus the ground truth.

    Parameters
    ----------
    person_id : int
        Id (>= 0) written into the SceneObject and PersonTruth.
    shape : BodyShape
    pose : str
        One of :data:`POSES`.
    position : array-like of shape (2,) or (3,)
        Floor point (x, y) below the hip centre (m); a z component is ignored.
    yaw : float
        Facing direction (rad, counter-clockwise from +x).
    phase : float
        Gait phase 0..1 (0 = right heel strike) for walking, running and carrying; periodic.
    seat_height : float or None
        Seat surface height for ``"sitting"`` (default 0.45 m, a chair); the thighs rest on it.
    arms : str or None
        Arm position of a standing person, one of :data:`ARM_POSITIONS` (default "down"),
        or of a sitting one, one of :data:`SITTING_ARMS` (default "lap").
    gait_amplitude : float or None
        Scale of the leg and arm swing (1 = normal stride, 0 = still); default
        :func:`default_gait_amplitude` of the pose. ``carrying`` with 0 stands still holding the box.
    bend : float or None
        Forward bend of the trunk for ``"bending"`` (rad, default 70 deg).
    carried_size : tuple of 3 floats
        Depth, width, height (m) of the box held in front when ``"carrying"``.
    rng : numpy.random.Generator or None
        When given, joint angles get a few degrees of natural variation.

    Returns
    -------
    objects : list of SceneObject
        The body (class PERSON, ``person_id``) and, for ``"carrying"`` or arms
        ``"phone"``, the held object (class CARRIED, person id -1).
    truth : PersonTruth
        ``height`` is the top of the head in this pose, the box bounds the body
        mesh, ``position`` is (x, y, 0) below the hip centre.
    """
    if person_id < 0:
        raise InputError(f"person_id must be >= 0, got {person_id}")
    if pose not in POSES:
        raise InputError(f"pose must be one of {POSES}, got {pose!r}")
    if arms is not None and pose not in ("standing", "sitting"):
        raise InputError(f"arms={arms!r} applies to the standing and sitting poses only, got pose {pose!r}")
    if arms is not None and arms not in (ARM_POSITIONS if pose == "standing" else SITTING_ARMS):
        raise InputError(f"arms of a {pose} person must be one of "
                         f"{ARM_POSITIONS if pose == 'standing' else SITTING_ARMS}, got {arms!r}")
    pos = np.asarray(position, dtype=np.float64)
    if pos.shape not in ((2,), (3,)) or not np.all(np.isfinite(pos)):
        raise InputError(f"position must be a finite (x, y), got {position!r}")
    if not np.isfinite(phase):
        raise InputError(f"phase must be finite, got {phase}")
    d = _dims(shape)
    p = _make_pose(pose, d, phase=float(phase) % 1.0, seat_height=seat_height, arms=arms,
                   gait_amplitude=gait_amplitude, bend=bend, carried_width=carried_size[1], rng=rng)
    parts, head, joints = _body(d, shape, p)
    dz = (p.lift - float(joints["feet_min"][0])) if p.grounded else float(p.hip_z)
    place = g.yaw_transform(yaw, (pos[0], pos[1], 0.0))
    local = g.transform(translation=(0.0, 0.0, dz))
    world = place @ local
    body = Mesh.concatenate(parts).transformed(world)
    objects = [SceneObject(f"person{person_id}", ObjectClass.PERSON, body, person_id)]

    if pose == "carrying":
        depth = carried_size[0]
        hands = 0.5 * (joints["left_hand"] + joints["right_hand"])
        centre = hands + np.array([depth / 2 - 0.06, 0.0, 0.0])
        rb = g.rot_y(p.trunk_pitch)
        carried = g.box(-0.5 * np.array(carried_size), 0.5 * np.array(carried_size)).transformed(
            world @ g.transform(rb, centre))
        objects.append(SceneObject(f"person{person_id}_carried", ObjectClass.CARRIED, carried))
    elif arms == "phone":  # standing or sitting
        palm = joints["right_palm"]
        hand_dir = joints["right_hand_dir"]
        rphone = np.stack([palm, np.cross(hand_dir, palm), hand_dir], axis=1)
        centre = joints["right_hand"] + palm * (d.hand_radii[0] + 0.006)
        phone = g.box((-0.005, -0.036, -0.072), (0.005, 0.036, 0.072)).transformed(world @ g.transform(rphone, centre))
        objects.append(SceneObject(f"person{person_id}_phone", ObjectClass.CARRIED, phone))

    lo, hi = body.vertices.min(axis=0), body.vertices.max(axis=0)
    head_top = float(head.transformed(world).vertices[:, 2].max())
    truth = PersonTruth(
        person_id=person_id,
        pose=pose,
        position=np.array([pos[0], pos[1], 0.0]),
        height=head_top,
        standing_height=shape.height,
        box_min=lo,
        box_max=hi,
        yaw=float(yaw),
    )
    return objects, truth


def move_person(objects: list[SceneObject], truth: PersonTruth, position: np.ndarray | tuple[float, float],
                yaw: float) -> tuple[list[SceneObject], PersonTruth]:
    """The same person (and what they hold) moved to stand at ``position`` facing ``yaw``; cheaper than rebuilding."""
    pos = np.asarray(position, dtype=np.float64)
    old = g.yaw_transform(truth.yaw, truth.position)
    new = g.yaw_transform(yaw, (pos[0], pos[1], 0.0))
    rel = new @ np.linalg.inv(old)
    moved = [SceneObject(o.name, o.cls, o.mesh.transformed(rel), o.person_id) for o in objects]
    body = [o for o in moved if o.person_id == truth.person_id]
    v = np.concatenate([o.mesh.vertices for o in body])
    return moved, PersonTruth(truth.person_id, truth.pose, np.array([pos[0], pos[1], 0.0]), truth.height,
                              truth.standing_height, v.min(axis=0), v.max(axis=0), float(yaw))


def random_pose_kwargs(pose: str, rng: np.random.Generator) -> dict:
    """Random keyword arguments of :func:`make_person` for ``pose``, drawn from ``rng``.

    Arms of a standing person, gait phase and amplitude of a walking, running or carrying
    one, the bend of a bending one, the carried box's size; always ``rng`` itself.
    """
    kw: dict = {"rng": rng}
    if pose == "standing":
        kw["arms"] = str(rng.choice(["down", "down", "crossed", "hips", "raised", "phone"]))
    if pose in ("walking", "running", "carrying"):
        kw["phase"] = float(rng.random())
        kw["gait_amplitude"] = float(rng.uniform(0.75, 1.1)) if pose != "carrying" else float(rng.uniform(0.0, 0.8))
    if pose == "bending":
        kw["bend"] = float(np.radians(rng.uniform(40, 90)))
    if pose == "carrying":
        kw["carried_size"] = tuple(rng.uniform([0.25, 0.35, 0.2], [0.45, 0.45, 0.45]))
    return kw


# ----------------------------------------------------------------------------- groups


def place_group(
    rng: np.random.Generator,
    n: int,
    centre: np.ndarray | tuple[float, float],
    spacing: tuple[float, float] = (0.4, 0.6),
    *,
    arrangement: str = "auto",
    yaw: float | None = None,
    body_width: float = 0.50,
    body_depth: float = 0.30,
) -> list[tuple[np.ndarray, float]]:
    """Floor positions and yaws of ``n`` people standing close together around ``centre``.

    Parameters
    ----------
    rng : numpy.random.Generator
    n : int
        Group size (1-6).
    centre : array-like of shape (2,)
    spacing : (float, float)
        Range of the distance (m) between neighbours' hip centres; each gap is drawn from it.
    arrangement : str
        "line" (side by side, facing the same way), "row" (a line whose members do not turn:
        closer than ``body_width``, shoulders and arms touch, as people pose for a photo), "circle"
        (facing the centre, equal gaps) or "auto" (pairs side by side, larger groups either way).
    yaw : float or None
        Facing direction of a line (random when None).
    body_width, body_depth : float
        Extent of a body across the shoulders (arms included) and of its trunk front to back (m).
        Neighbours in a line closer than ``body_width`` turn their shoulders
        (alternately left and right) so that their bodies do not overlap along the
        row. A circle keeps the faces 0.36 m from its centre (at least 0.62 m
        between three, 0.51 m between four) and 0.5 m between five or more.
        Bodies with the arms down then stay apart above hip height; hands and feet
        of close neighbours may touch.

    Returns
    -------
    list of (position (2,), yaw)
        Neighbours are consecutive in the list (and the last and first in a circle).
    """
    lo, hi = spacing
    if not 1 <= n <= 6:
        raise InputError(f"place_group: n must be 1-6, got {n}")
    if not 0.3 <= lo <= hi <= 2.0:
        raise InputError(f"place_group: spacing must satisfy 0.3 <= lo <= hi <= 2.0, got {spacing}")
    if arrangement not in ("auto", "line", "row", "circle"):
        raise InputError(f"place_group: arrangement must be 'auto', 'line', 'row' or 'circle', got {arrangement!r}")
    c = np.asarray(centre, dtype=np.float64)[:2]
    if arrangement == "auto":
        arrangement = "line" if n <= 2 or rng.random() < 0.5 else "circle"
    if n == 1:
        return [(c.copy(), float(rng.uniform(-np.pi, np.pi)) if yaw is None else float(yaw))]
    if arrangement == "circle" and n >= 3:
        # faces at least 0.36 m from the centre (no chest meets another), shoulders apart in big circles
        least = min(hi, max(lo, 2 * 0.36 * np.sin(np.pi / n), 0.5 if n >= 5 else 0.0))
        gap = float(rng.uniform(least, hi))
        radius = gap / (2.0 * np.sin(np.pi / n))
        start = rng.uniform(-np.pi, np.pi)
        out = []
        for k in range(n):
            ang = start + 2.0 * np.pi * k / n
            pos = c + radius * np.array([np.cos(ang), np.sin(ang)])
            out.append((pos, float(np.arctan2(np.sin(ang + np.pi), np.cos(ang + np.pi)))))
        return out
    facing = float(rng.uniform(-np.pi, np.pi)) if yaw is None else float(yaw)
    gaps = rng.uniform(lo, hi, size=n - 1)
    offsets = np.concatenate([[0.0], np.cumsum(gaps)])
    offsets -= offsets.mean()
    left = np.array([-np.sin(facing), np.cos(facing)])
    # turn each member so that half its extent along the row fits half the gap to each neighbour (2 cm spare)
    # the body seen from above: the shoulder line (arms included, 0.10 m deep) and an elliptic trunk
    angles = np.radians(np.arange(0.0, 90.5, 1.0))
    shoulders = 0.5 * (body_width * np.cos(angles) + 0.10 * np.sin(angles))
    trunk = 0.5 * np.hypot(0.7 * body_width * np.cos(angles), body_depth * np.sin(angles))
    extent = np.maximum(shoulders, trunk)
    out = []
    for k, o in enumerate(offsets):
        turn = 0.0  # a row: nobody turns
        if arrangement != "row":  # a line (or a "circle" of one or two)
            near = min(gaps[max(k - 1, 0)] if k > 0 else np.inf, gaps[k] if k < n - 1 else np.inf)
            ok = np.flatnonzero(extent <= 0.5 * near - 0.02)
            turn = float(angles[ok[0]]) if len(ok) else float(angles[np.argmin(extent)])
        sign = 1.0 if k % 2 == 0 else -1.0
        out.append((c + o * left, facing + sign * turn + float(rng.normal(0.0, np.radians(4)))))
    return out
