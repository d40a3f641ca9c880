"""Limb twist limits and the torso chain (issue #3): geometric facts about the poses."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from daskel_app.engine.laban2skel import rig as rig_module
from daskel_app.engine.laban2skel.gestures import (
    DRAG_BEND,
    MAX_BEND,
    REACH_SIDE,
    solve_chain,
    solve_limb,
    transported_twist,
)
from daskel_app.engine.laban2skel.rig import ARM_TWIST_LIMIT, SIDES, THIGH_TWIST_LIMIT, Rig
from daskel_app.engine.laban2skel.solve import score_to_motion
from daskel_app.engine.skel2laban import motion_to_score
from daskel_app.engine.skel2laban.articulated import twist_dragged
from daskel_app.notation.formats import load_score
from daskel_app.notation.parts import part
from daskel_app.notation.score import Movement, Score
from daskel_app.notation.symbols import is_turn
from daskel_app.skeleton.dancer import default_skeleton, map_parts

SCORES = Path(__file__).parents[2] / "scores"
LOWER_PARTS = ["lower_arm_left", "lower_arm_right", "lower_leg_left", "lower_leg_right"]


def shortest_turn(a: np.ndarray, b: np.ndarray) -> Rotation:
    """The least rotation taking unit vector a onto b (not opposite)."""
    axis = np.cross(a, b)
    angle = math.atan2(np.linalg.norm(axis), float(a @ b))
    return Rotation.from_rotvec(axis / max(np.linalg.norm(axis), 1e-12) * angle)


def upper_twist(parent: Rotation, root: Rotation, limb) -> float:
    """Degrees the upper segment is turned about its line from its rest twist:
    the hinge's rest axis carried by the root's world rotation, against the same
    axis carried by the least turn of the rest pose onto the segment."""
    rest = parent.apply(limb.upper_rest)
    line = root.apply(limb.upper_rest)
    natural = (shortest_turn(rest, line) * parent).apply(limb.hinge_rest)
    actual = root.apply(limb.hinge_rest)
    return math.degrees(math.atan2(line @ np.cross(natural, actual), natural @ actual))


def limb_of(rig: Rig, name: str):
    side = name.rsplit("_", 1)[1]
    return rig.arms[side] if "arm" in name else rig.legs[side]


def neutral_upper(name: str) -> np.ndarray:
    upper = "upper_arm_" if "arm" in name else "leg_"
    return np.array(part(upper + name.rsplit("_", 1)[1]).neutral, dtype=float)


def largest_turn_a_frame(moves: list[Movement], joint: str) -> float:
    """Degrees: the most `joint` turns from one frame to the next of the score
    `moves` at 120 bpm, solved at 60 fps."""
    motion = score_to_motion(Score(tempo_bpm=120, movements=moves), fps=60)
    q = Rotation.from_quat(motion.rotations[:, motion.skeleton.names.index(joint)])
    return float(np.degrees((q[:-1].inv() * q[1:]).magnitude()).max())


@pytest.mark.parametrize("name", LOWER_PARTS)
def test_every_lower_code_is_reached_by_a_hinge_within_the_twist_limit(name):
    # the upper segment hangs (its neutral); the lower one is sent to every code
    rig = Rig(default_skeleton(), limit_twists=True)
    limb = limb_of(rig, name)
    limit = math.degrees(ARM_TWIST_LIMIT if "arm" in name else THIGH_TWIST_LIMIT)
    codes = list(range(1, 28))
    want = np.array([part(name).target_vector(c) for c in codes])
    n = len(codes)
    identity = np.broadcast_to(np.eye(3), (n, 3, 3))
    pose = solve_limb(limb, identity, np.tile(neutral_upper(name), (n, 1)), want, None)
    parent = Rotation.identity()
    for i, code in enumerate(codes):
        root = Rotation.from_matrix(pose.root[i])
        middle = Rotation.from_matrix(pose.middle[i])
        seen = (root * middle).apply(limb.lower_rest)
        error = math.degrees(math.acos(np.clip(seen @ want[i], -1.0, 1.0)))
        assert error < 5.0, (name, code, error)
        # the middle joint turns about its hinge only (to a hundredth of a
        # degree: the upper segment's place is found by halving), one way, at
        # most MAX_BEND
        rotvec = middle.as_rotvec()
        along = rotvec @ limb.hinge_rest
        assert np.linalg.norm(rotvec - along * limb.hinge_rest) < 1e-4, (name, code)
        assert -1e-9 <= along <= MAX_BEND + 1e-9, (name, code)
        assert abs(upper_twist(parent, root, limb)) <= limit + 1e-6, (name, code)


@pytest.mark.parametrize("name", ["lower_arm_left", "lower_leg_right"])
def test_a_lower_code_the_hinge_reaches_leaves_the_upper_segment_where_it_is(name):
    # forward for a forearm under a hanging arm, back for a shin under a hanging
    # thigh: the hinge bends there with no twist, so nothing else moves
    rig = Rig(default_skeleton(), limit_twists=True)
    limb = limb_of(rig, name)
    code = 11 if "arm" in name else 15  # forward middle / backward middle
    hanging = neutral_upper(name)[None]
    pose = solve_limb(
        limb, np.eye(3)[None], hanging, np.array([part(name).target_vector(code)]), None
    )
    np.testing.assert_allclose(pose.upper, hanging, atol=1e-12)


def sphere(count: int) -> np.ndarray:
    """`count` unit vectors spread evenly over the sphere (a Fibonacci lattice)."""
    i = np.arange(count) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / count)
    around = math.pi * (1.0 + math.sqrt(5.0)) * i
    return np.stack(
        [np.cos(around) * np.sin(polar), np.cos(polar), np.sin(around) * np.sin(polar)], axis=1
    )


def needed_twist(limb, upper: np.ndarray, lower: np.ndarray) -> np.ndarray:
    """Radians `(n,)` the hinge needs the upper segment turned from its rest twist
    to bend onto `lower` (parent at rest), by scipy's least turn of the rest pose."""
    axis = np.cross(limb.upper_rest, upper)
    size = np.linalg.norm(axis, axis=1)
    angle = np.arctan2(size, upper @ limb.upper_rest)
    turn = Rotation.from_rotvec(axis * (angle / np.maximum(size, 1e-12))[:, None])
    natural = turn.apply(limb.hinge_rest)
    plane = np.cross(upper, lower)
    twist = np.arctan2(
        np.sum(upper * np.cross(natural, plane), axis=1), np.sum(natural * plane, axis=1)
    )
    return np.where(np.linalg.norm(plane, axis=1) > 1e-6, twist, 0.0)


def outside_torso(rig: Rig, limb, upper: np.ndarray, lower: np.ndarray, radius: float):
    """`(n,)` bool: elbow and wrist, from the rest shoulder along `upper` and
    `lower`, further than `radius` from the rest line hips → top of the spine."""
    a, b = rig.rest[rig.hips], rig.spine.tip
    elbow = rig.rest[limb.root] + limb.upper_length * upper
    ok = np.ones(len(upper), dtype=bool)
    for point in (elbow, elbow + limb.lower_length * lower):
        t = np.clip((point - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        ok &= np.linalg.norm(point - a - t[:, None] * (b - a), axis=1) >= radius
    return ok


def test_the_twist_of_a_hinge_sampled_without_matrices_is_the_swung_rest_hinge_twist():
    rng = np.random.default_rng(3)
    limb = Rig(default_skeleton(), limit_twists=True).arms["left"]
    upper = rng.normal(size=(200, 3))
    lower = rng.normal(size=(200, 3))
    upper /= np.linalg.norm(upper, axis=1, keepdims=True)
    lower /= np.linalg.norm(lower, axis=1, keepdims=True)
    got = transported_twist(limb.upper_rest, limb.hinge_rest, upper, lower)
    want = needed_twist(limb, upper, lower)
    np.testing.assert_allclose(np.angle(np.exp(1j * (got - want))), 0.0, atol=1e-9)


# the lower codes a hinge under the hanging upper segment cannot reach within the limit
UNREACHED = {
    "lower_arm_left": [5, 6, 7, 14, 15, 16, 23, 24, 25],
    "lower_leg_right": [1, 2, 3, 4, 8, 9, 11, 12, 13, 17, 18, 20, 21, 22, 26, 27],
}


@pytest.mark.parametrize("name", sorted(UNREACHED))
def test_a_lower_code_the_hinge_cannot_reach_moves_the_upper_segment_as_little_as_it_can(name):
    # against every place of a fine lattice of the sphere (about 1.3° apart) where
    # the hinge bends the limb onto the code within the twist limit, by 45°
    # (DRAG_BEND) to MAX_BEND, an arm's elbow and wrist outside the torso: the
    # solver's place is as near the hanging direction (less REACH_SIDE of its
    # reach along the open side) as the nearest of them, and is one of them
    rig = Rig(default_skeleton(), limit_twists=True)
    limb = limb_of(rig, name)
    arm = "arm" in name
    places = sphere(24_000)
    hanging = neutral_upper(name)
    codes = UNREACHED[name]
    lower = np.array([part(name).target_vector(c) for c in codes])
    n = len(codes)
    pose = solve_limb(
        limb, np.broadcast_to(np.eye(3), (n, 3, 3)), np.tile(hanging, (n, 1)), lower, None
    )

    def cost(u: np.ndarray) -> np.ndarray:
        return np.arccos(np.clip(u @ hanging, -1, 1)) - REACH_SIDE * (u @ limb.open_side)

    for i, code in enumerate(codes):
        v = np.tile(lower[i], (len(places), 1))
        bend = np.arccos(np.clip(places @ lower[i], -1, 1))
        ok = (bend >= DRAG_BEND) & (bend <= MAX_BEND)
        twist = np.full(len(places), np.inf)
        twist[ok] = needed_twist(limb, places[ok], v[ok])
        ok &= np.abs(twist) <= limb.twist_limit
        if arm:
            ok &= outside_torso(rig, limb, places, v, limb.torso_radius)
        best = cost(places[ok]).min()
        got = pose.upper[i : i + 1]
        # within 1° of the lattice's best, and no better than its spacing allows
        assert best - math.radians(2.5) <= cost(got)[0] <= best + math.radians(1.0), (name, code)
        got_bend = math.acos(np.clip(got[0] @ lower[i], -1, 1))
        assert DRAG_BEND - 1e-9 <= got_bend <= MAX_BEND + 1e-9, (name, code)
        assert abs(needed_twist(limb, got, lower[i : i + 1])[0]) <= limb.twist_limit + 1e-9
        if arm:
            assert outside_torso(rig, limb, got, lower[i : i + 1], limb.torso_radius)[0]


@pytest.mark.parametrize("name", [*LOWER_PARTS, "hand_left", "hand_right"])
def test_with_the_twist_limit_every_code_of_a_lower_part_comes_back_from_skel2laban(
    name, monkeypatch
):
    # the upper segment a lower part's symbol moves is read as dragged, not as
    # the upper part's own symbol (articulated.twist_dragged)
    monkeypatch.setattr(rig_module, "LIMIT_TWISTS", True)
    score = load_score(SCORES / f"unit-{name}.daskel.json")
    notated = motion_to_score(score_to_motion(score, fps=30), bpm=60)
    wrong = []
    for m in score.for_part(name):
        got = notated.at(name, m.start + 0.5)
        want = 19 if m.code == 10 else m.code  # place middle is place low for a limb
        if got is None or got.code != want:
            wrong.append((m.start, want, None if got is None else got.code))
    assert wrong == []


def test_an_upper_segment_is_dragged_only_as_far_as_its_lower_part_needs():
    # a shin forward low under a hanging thigh: the knee cannot bend it there
    # within 50° of twist; the thigh at the place the solver moved it to was
    # dragged; the thigh left hanging (half a turn of twist), or at a place the
    # knee reaches the shin from that is 50° further from hanging (less
    # REACH_SIDE of its reach along the open side), was not
    rig = Rig(default_skeleton(), limit_twists=True)
    limb = rig.legs["left"]
    down = np.array([0.0, -1.0, 0.0])
    shin = np.array(part("lower_leg_left").target_vector(20))
    moved = solve_limb(limb, np.eye(3)[None], down[None], shin[None], None).upper[0]
    assert twist_dragged("leg_left", down, moved, shin)
    assert not twist_dragged("leg_left", down, down, shin)

    def cost(u: np.ndarray) -> np.ndarray:
        return np.arccos(np.clip(u @ down, -1, 1)) - REACH_SIDE * (u @ limb.open_side)

    places = sphere(4000)
    reach = np.abs(needed_twist(limb, places, np.tile(shin, (len(places), 1)))) <= limb.twist_limit
    bend = np.arccos(np.clip(places @ shin, -1, 1))
    far = cost(places) >= cost(moved[None])[0] + math.radians(50.0)
    ok = places[reach & far & (bend >= DRAG_BEND) & (bend <= MAX_BEND)]
    further = ok[np.argmax(ok @ moved)]
    assert not twist_dragged("leg_left", down, further, shin)
    # a forearm forward of a hanging arm: the elbow bends there, no drag at all
    forward = np.array(part("lower_arm_left").target_vector(11))
    assert not twist_dragged("upper_arm_left", down, down, forward)


@pytest.mark.parametrize("name", LOWER_PARTS)
def test_the_unit_case_of_a_lower_part_keeps_knee_or_elbow_within_the_twist_limit(
    name, monkeypatch
):
    monkeypatch.setattr(rig_module, "LIMIT_TWISTS", True)
    score = load_score(SCORES / f"unit-{name}.daskel.json")
    motion = score_to_motion(score, fps=30)
    rig = Rig(motion.skeleton)
    limb = limb_of(rig, name)
    limit = math.degrees(ARM_TWIST_LIMIT if "arm" in name else THIGH_TWIST_LIMIT)
    joints = map_parts(motion.skeleton)[name]
    positions, rotations = motion.world_transforms()
    parent = motion.parents[limb.root]
    for m in score.for_part(name):
        if is_turn(m.code):
            continue
        f = int(round(m.end * score.seconds_per_beat * motion.fps))
        base, end = joints.endpoints(motion.skeleton, positions[f], rotations[f])
        seen = (end - base) / np.linalg.norm(end - base)  # the dancer faces +z throughout
        error = math.degrees(math.acos(np.clip(seen @ part(name).target_vector(m.code), -1, 1)))
        assert error < 5.0, (name, m.code, error)
        twist = upper_twist(
            Rotation.from_quat(rotations[f, parent]),
            Rotation.from_quat(rotations[f, limb.root]),
            limb,
        )
        assert abs(twist) <= limit + 0.5, (name, m.code, twist)


def test_a_twist_of_a_straight_chain_moves_none_of_its_joints():
    # twisting a torso about its own line turns each vertebra about its own
    # segment: with collinear offsets no joint moves, however the line is bent
    rig = Rig(default_skeleton())
    chain = rig.spine
    target = np.array([part("body").target_vector(27)])  # low left-forward
    identity = np.eye(3)[None]
    points = []
    for twist in (0.0, math.pi / 2):
        locals_, _ = solve_chain(chain, identity, target, np.array([twist]), rig.rest)
        world, at = np.eye(3), rig.rest[chain.joints[0]]
        path = [at]
        for i, j in enumerate(chain.joints):
            world = world @ locals_[i][0]
            nxt = rig.rest[chain.joints[i + 1]] if i + 1 < len(chain.joints) else chain.tip
            at = at + world @ (nxt - rig.rest[j])
            path.append(at)
        points.append(np.array(path))
    np.testing.assert_allclose(points[1], points[0], atol=1e-9)


def test_the_unit_body_score_keeps_hands_above_the_floor_and_its_neck_from_flipping():
    # fingertips (end sites) included; a neck that flips turns some 90° or more
    # from one frame to the next (half a turn over two frames)
    score = load_score(SCORES / "unit-body.daskel.json")
    motion = score_to_motion(score, fps=30)
    positions, rotations = motion.world_transforms()
    assert positions[..., 1].min() > -0.005
    for j, offset in motion.skeleton.end_sites.items():
        tips = positions[:, j] + Rotation.from_quat(rotations[:, j]).apply(offset)
        assert tips[:, 1].min() > -0.005, motion.joint_names[j]
    rig = Rig(motion.skeleton)
    for j in (*rig.neck.joints, *rig.spine.joints):
        r = Rotation.from_quat(motion.rotations[:, j])
        step = np.degrees((r[:-1].inv() * r[1:]).magnitude())
        assert step.max() < 60.0, (motion.joint_names[j], step.max())


def _reachable_lower_arm_codes(held: int | None, side: str) -> list[tuple[int | None, int]]:
    """The lower arm codes whose direction an elbow can bend to from the upper
    arm `held` (None: hanging): within MAX_BEND of it (straight up from a
    hanging arm is not)."""
    upper = part(f"upper_arm_{side}")
    line = np.array(upper.neutral if held is None else upper.target_vector(held), dtype=float)
    lower = part(f"lower_arm_{side}")
    return [
        (held, code)
        for code in range(1, 28)
        if math.acos(np.clip(line @ lower.target_vector(code), -1, 1)) < MAX_BEND - 1e-6
    ]


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("held", [None, "out"])
def test_an_upper_arm_turns_as_the_elbow_bends_not_at_once(side, held):
    """A lower arm bending from straight to a direction whose bend plane needs
    the upper arm turned about its line (a forearm back, from a hanging arm or
    one held out to the side, needs it turned half round) turns it as the elbow
    bends: spread over the movement, at no frame faster than 1.1 × its whole
    turn over the movement's duration. It turned at once, up to 54° a frame at
    60 fps."""
    code_out = 13 if side == "right" else 17  # the arm's own side
    upper_joint = "RightArm" if side == "right" else "LeftArm"
    fps, bpm = 60, 120
    worst = []
    for held_code, code in _reachable_lower_arm_codes(None if held is None else code_out, side):
        moves = [Movement("support_left", 1, 0.0, 1.0)]
        if held_code is not None:
            moves.append(Movement(f"upper_arm_{side}", held_code, 0.0, 1.0))
        moves.append(Movement(f"lower_arm_{side}", code, 1.0, 1.0))
        motion = score_to_motion(Score(tempo_bpm=bpm, movements=moves), fps=fps)
        q = Rotation.from_quat(motion.rotations[:, motion.skeleton.names.index(upper_joint)])
        beats = np.arange(motion.frame_count) / fps * bpm / 60
        first, last = np.searchsorted(beats, [1.0 - 1e-9, 2.0 - 1e-9])
        whole = (q[first].inv() * q[last]).magnitude()
        steps = (q[first:last].inv() * q[first + 1 : last + 1]).magnitude()
        allowed = 1.1 * whole / (last - first)
        if steps.max() > allowed + 1e-9:
            worst.append((code, round(math.degrees(steps.max()), 1)))
    assert worst == []


@pytest.mark.parametrize(("side", "up_to", "lower_to"), [("right", 5, 13), ("left", 7, 17)])
def test_an_upper_arm_moving_while_its_elbow_bends_turns_without_a_jump(side, up_to, lower_to):
    """The upper arm swings from forward low to side-back high while its forearm
    leaves it for the side (mirrored for the left arm). The turn its bend plane
    asks for passes half a turn on the way, as the share of it taken grows: a
    share of −180° and then of +180° jumped 107° in a frame at 60 fps. Taken
    within half a turn of the turn at the blend's end, it moves at most 10° a
    frame."""
    moves = [
        Movement("support_left", 1, 0.0, 4.0),
        Movement(f"upper_arm_{side}", 20, 0.0, 1.0),
        Movement(f"upper_arm_{side}", up_to, 1.0, 2.0),
        Movement(f"lower_arm_{side}", lower_to, 1.0, 2.0),
    ]
    assert largest_turn_a_frame(moves, "RightArm" if side == "right" else "LeftArm") < 10.0


@pytest.mark.parametrize(("side", "from_code", "to_code"), [("right", 11, 14), ("left", 11, 16)])
def test_a_lower_arm_written_where_its_upper_arm_goes_does_not_untwist_at_the_end(
    side, from_code, to_code
):
    """Upper and lower arm both written to the same direction: the lower arm,
    leaving its limb on an arc of its own, runs ahead of the upper one, so the
    elbow bends the wrong way on the way. The turn of that bend plane was
    taken, about half a turn, and dropped to none as the arm came straight at
    the end (69° in a frame at 60 fps). A blend that ends straight takes none
    of the turn: the upper arm moves under 10° a frame."""
    moves = [
        Movement("support_left", 1, 0.0, 4.0),
        Movement(f"upper_arm_{side}", from_code, 0.0, 1.0),
        Movement(f"upper_arm_{side}", to_code, 1.0, 2.0),
        Movement(f"lower_arm_{side}", to_code, 1.0, 2.0),
    ]
    assert largest_turn_a_frame(moves, "RightArm" if side == "right" else "LeftArm") < 10.0


def test_an_arm_going_round_behind_the_body_with_a_hand_held_turns_without_a_jump():
    """Found by review: a right arm to left-back high (round behind the body),
    its forearm to left-back low and its hand held to the right. Of the ways
    round, the first that keeps the arm out of the body is taken, not the one
    a cost of length against depth in the body picked: that one brought the
    elbow to straight against the wrist's pull and the upper arm turned 107° in
    a frame at 60 fps (72° at the last stop, on the great circle)."""
    moves = [
        Movement("support_left", 10, 0.0, 7.0),
        Movement("support_right", 10, 0.0, 7.0),
        Movement("upper_arm_right", 7, 0.0, 2.0),
        Movement("lower_arm_right", 25, 0.0, 2.0),
        Movement("hand_right", 13, 0.5, 0.5),
    ]
    assert largest_turn_a_frame(moves, "RightArm") < 10.0


@pytest.mark.parametrize("side", SIDES)
def test_a_hand_bent_back_under_a_raised_arm_turns_the_arm_as_it_goes(side):
    """An arm at place high, its hand taken back (backward middle) over two
    beats, no lower arm symbol: once the hand bends past the wrist's limit,
    its pull bends the elbow, and a straight limb's hinge has no plane, so
    the first degree of that bend turned the upper arm 108° in a frame at
    60 fps. The arm turns about its own line as the hand nears the limit, so
    the elbow bends in the plane it is already in: the hand's quarter turn
    over a second spreads the arm's turn over frames (under 15° each, where
    even a half turn over the hand's last 40° of bend, a third of the
    movement, is 9° a frame)."""
    moves = [
        Movement("support_left", 10, 0.0, 4.0),
        Movement("support_right", 10, 0.0, 4.0),
        Movement(f"upper_arm_{side}", 1, 0.0, 1.0),
        Movement(f"hand_{side}", 15, 0.5, 2.0),
    ]
    prefix = "Right" if side == "right" else "Left"
    for joint in ("Arm", "ForeArm", "Hand"):
        assert largest_turn_a_frame(moves, prefix + joint) < 15.0


@pytest.mark.parametrize("side", SIDES)
def test_a_hand_held_back_while_the_arm_swings_up_does_not_take_the_elbow_through_straight(side):
    """An arm from hanging to left-back high (right-back high for the left
    arm) bends its elbow forward on the way (the arc), while its hand goes
    back (backward middle) over the first half beat. The wrist's pull against
    the arc's bend took the elbow through straight, its bend plane reversing:
    the upper arm turned 108° in a frame at 60 fps. The lower arm now swings
    round the upper one toward the hand's side as the hand bends toward the
    limit: the half turn that asks for, over the hand's quarter second (15
    frames), is 12° a frame on average; it stays within twice that."""
    code = 7 if side == "right" else 5
    moves = [
        Movement("support_left", 10, 0.0, 4.0),
        Movement("support_right", 10, 0.0, 4.0),
        Movement(f"upper_arm_{side}", code, 1.5, 2.0),
        Movement(f"hand_{side}", 15, 1.5, 0.5),
    ]
    prefix = "Right" if side == "right" else "Left"
    assert largest_turn_a_frame(moves, prefix + "Arm") < 24.0


def test_a_lower_arm_leaving_a_straight_arm_keeps_the_turn_the_hand_gave_it():
    """Found by review: a left arm out to the side, its hand bent back (the
    straight arm turned about its line toward the hand's plane, some 140°),
    then a lower arm symbol: its blend started from the lower arm's own
    plane's share, none, and the turn the arm carried dropped in a frame (58°
    at 60 fps). The blend starts from the turn it had following, and takes its
    own plane's as it goes: from the blend's start the upper arm turns as
    little a frame as the blend's own pace asks (under 10°)."""
    moves = [
        Movement("support_left", 10, 0.0, 6.0),
        Movement("support_right", 10, 0.0, 6.0),
        Movement("upper_arm_left", 17, 0.25, 0.5),
        Movement("lower_arm_left", 26, 1.0, 1.0),
        Movement("hand_left", 15, 0.25, 1.0),
    ]
    fps, start = 60, 1.0
    motion = score_to_motion(Score(tempo_bpm=120, movements=moves), fps=fps)
    q = Rotation.from_quat(motion.rotations[:, motion.skeleton.names.index("LeftArm")])
    turns = np.degrees((q[:-1].inv() * q[1:]).magnitude())
    frame = round(start * 0.5 * fps)  # 120 bpm: half a second a beat
    assert turns[frame : frame + 6].max() < 10.0
