"""The staff scene follows the score edit by edit, and the render command draws it."""

import subprocess
import sys

import pytest
from PySide6.QtCore import QPointF
from PySide6.QtGui import QColor, QImage

from daskel_app.cli import main
from daskel_app.notation.formats import save_score
from daskel_app.notation.score import Movement, Score
from daskel_app.ui.staff import StaffScene, SymbolItem
from daskel_app.ui.staff import layout as L


def test_one_symbol_per_movement_bottom_at_its_start_height_its_duration(walk):
    scene = StaffScene(walk)
    items = [i for i in scene.items() if isinstance(i, SymbolItem)]
    assert {i.movement for i in items} == set(walk.movements) and len(items) == len(walk)
    arm = scene.item_for(Movement("upper_arm_right", 20, 0.0, 2.0)).symbol_rect()
    assert arm.bottom() == pytest.approx(L.y_of(0.0) - L.SYMBOL_GAP)
    assert arm.height() == pytest.approx(2 * L.BEAT_HEIGHT - 2 * L.SYMBOL_GAP)
    assert arm.left() > 0  # right parts right of the centre line
    assert scene.item_for(Movement("support_left", 11, 0.0, 1.0)).symbol_rect().right() < 0
    scene.close()


def test_columns_mirror_about_the_centre_line_with_body_and_head_on_the_right():
    order_right = ["support_right", "leg_right", "lower_leg_right", "body"]
    order_right += ["upper_arm_right", "lower_arm_right", "hand_right", "head"]
    xs = [L.column_left(n) for n in order_right]
    assert xs == sorted(xs) and xs[0] == 0
    for name in ("support", "leg", "lower_leg", "upper_arm", "lower_arm", "hand"):
        assert L.column_left(f"{name}_left") == -L.column_left(f"{name}_right") - L.COLUMN_WIDTH
    assert L.part_at(-L.column_left("body") - L.COLUMN_WIDTH / 2) is None  # the empty column


def test_an_edit_replaces_only_the_items_it_touches(walk):
    scene = StaffScene(walk)
    before = {m: scene.item_for(m) for m in walk.movements}
    old = Movement("support_right", 11, 1.0, 1.0)
    new = walk.move(old, 3.0)
    assert scene.item_for(old) is None and scene.item_for(new) is not None
    for m, item in before.items():
        if m != old:
            assert scene.item_for(m) is item
    scene.close()


def test_a_gesture_that_ends_early_gets_a_hold_sign():
    walk = Score("arm", 120, 4, [Movement("upper_arm_right", 20, 0.0, 2.0)])
    scene = StaffScene(walk)
    hold = scene._holds["upper_arm_right"]
    assert not hold.isVisible()  # it ends with the score
    walk.add(Movement("support_right", 11, 3.0, 2.0))  # now the score lasts 5 beats
    assert hold.isVisible()
    assert hold.pos().y() < L.y_of(2.0)  # just above the arm's last symbol
    assert "support_left" not in scene._holds  # a gap in a support column is no hold
    scene.close()


def _png_ink(path, scene_x, scene_y, rect_left, rect_top, scale):
    img = QImage(str(path))
    x = int((scene_x - rect_left) * scale)
    y = int((scene_y - rect_top) * scale)
    return QColor(img.pixel(x, y)).lightness() < 128


def test_render_writes_png_svg_and_pdf(tmp_path, walk, capsys):
    src = tmp_path / "walk.daskel.json"
    save_score(walk, src)
    for ext in ("png", "svg", "pdf"):
        out = tmp_path / f"walk.{ext}"
        assert main(["render", str(src), "-o", str(out), "--width", "400"]) == 0
        assert out.stat().st_size > 500
    assert (tmp_path / "walk.svg").read_text().lstrip().startswith("<?xml")
    assert (tmp_path / "walk.pdf").read_bytes().startswith(b"%PDF")
    img = QImage(str(tmp_path / "walk.png"))
    assert img.width() == 400
    # the low-level arm symbol is black in its middle, where the scene says it is
    scene = StaffScene(walk, editable=False, title=True)
    rect, scale = scene.sceneRect(), 400 / scene.sceneRect().width()
    c = scene.item_for(Movement("upper_arm_right", 20, 0.0, 2.0)).symbol_rect().center()
    assert _png_ink(tmp_path / "walk.png", c.x(), c.y(), rect.left(), rect.top(), scale)
    assert _png_ink(tmp_path / "walk.png", 0.0, L.y_of(0.5), rect.left(), rect.top(), scale)
    blank = QPointF(L.column_left("hand_left") + 5, L.y_of(1.0))
    assert not _png_ink(tmp_path / "walk.png", blank.x(), blank.y(), rect.left(), rect.top(), scale)
    scene.close()


def test_render_refuses_an_unknown_picture_format_naming_the_file(tmp_path, walk):
    src = tmp_path / "walk.daskel.json"
    save_score(walk, src)
    out = tmp_path / "walk.gif"
    proc = subprocess.run(
        [sys.executable, "-m", "daskel_app", "render", str(src), "-o", str(out)],
        capture_output=True,
        text=True,
        env={"QT_QPA_PLATFORM": "offscreen", "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(out) in lines[0] and ".gif" in lines[0]
    assert not out.exists()


def test_render_of_a_bad_score_is_one_line_naming_it(tmp_path, capsys):
    bad = tmp_path / "bad.daskel.json"
    bad.write_text('{"format": "daskel-score", "version": 1, "movements": [\n  {"part": "x"')
    assert main(["render", str(bad), "-o", str(tmp_path / "o.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0]


# -- a long score's items, made lazily ----------------------------------------------


def _long_score():
    from benchmarks.scores import busy_score

    score = busy_score(1.0)  # a minute, every column busy: ~1,000 movements
    assert len(score) > 2 * scene_module().EAGER_MOVEMENTS
    return score


def scene_module():
    from daskel_app.ui.staff import scene

    return scene


def test_a_long_scores_items_come_in_slices_and_each_at_its_place(qtbot):
    score = _long_score()
    scene = StaffScene(score)
    made = [i for i in scene.items() if isinstance(i, SymbolItem)]
    assert not scene.filled and len(made) < len(score)  # nothing made in one go
    qtbot.waitUntil(lambda: scene.filled, timeout=10000)  # the event loop's idle slices
    items = [i for i in scene.items() if isinstance(i, SymbolItem)]
    assert {i.movement for i in items} == set(score.movements) and len(items) == len(score)
    for item in items:  # each where the layout puts its movement
        m = item.movement
        assert item.symbol_rect() == L.symbol_rect_at(m.part, m.start, m.duration)
    scene.close()


def test_an_item_asked_for_before_its_slice_is_made_then(qtbot):
    score = _long_score()
    scene = StaffScene(score)
    last = score.movements[-1]
    item = scene.item_for(last)  # far up the score: not reached by a slice yet
    assert item is not None and item.movement == last and item.scene() is scene
    assert scene.item_for(last) is item  # made once
    scene.select_movements([score.movements[-2]])
    assert scene.selected_movements() == [score.movements[-2]]
    pos = item.symbol_rect().center()
    assert scene.symbol_at(pos) is item
    assert len(scene.symbol_items()) == len(score) and scene.filled  # all, now
    scene.close()


def test_a_movement_removed_before_its_item_was_made_never_gets_one(qtbot):
    score = _long_score()
    scene = StaffScene(score)
    gone = score.movements[-1]
    score.remove(gone)
    qtbot.waitUntil(lambda: scene.filled, timeout=10000)
    assert scene.item_for(gone) is None
    assert gone not in {i.movement for i in scene.symbol_items()}
    assert len(scene.symbol_items()) == len(score)
    scene.close()


def test_the_view_makes_the_items_it_shows_at_once(qtbot):
    from daskel_app.ui.staff.view import StaffView

    score = _long_score()
    view = StaffView(score)
    view.resize(500, 700)
    view.show()
    qtbot.waitExposed(view)
    view.staff._fill_timer.stop()  # no idle slices: only what the view asks for

    def shown_movements():
        rect = view.mapToScene(view.viewport().rect()).boundingRect()
        lo, hi = L.beat_of(rect.bottom()), L.beat_of(rect.top())
        return {m for m in score.movements if m.end > lo and m.start < hi}

    def made():
        return set(view.staff._items)

    assert shown_movements() and shown_movements() <= made()
    view.set_cursor(score.length_beats - 4.0)  # "follow" off: nothing scrolls
    view.scroll_to_beat(score.length_beats - 4.0)  # scrolled to the end of the score
    assert shown_movements() <= made() and len(made()) < len(score)
    view.set_zoom(0.3)  # zoomed out: more beats in view
    assert shown_movements() <= made()
    view.staff.close()
