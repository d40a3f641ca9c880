"""MovementPanel: the selected movement's part, code, start and duration, editable."""

from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QComboBox, QDoubleSpinBox, QFormLayout, QWidget

from daskel_app.notation.parts import PARTS
from daskel_app.notation.score import GRID, Movement
from daskel_app.notation.symbols import ALL_CODES, code_name


class MovementPanel(QWidget):
    """Shows one movement; an edit emits `edited(old, new)` for the caller to apply."""

    edited = Signal(object, object)  # old Movement, new Movement

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("movementPanel")
        self.movement: Movement | None = None
        form = QFormLayout(self)
        self.part_box = QComboBox(self)
        for p in PARTS:
            self.part_box.addItem(p.label, p.name)
        self.code_box = QComboBox(self)
        for code in ALL_CODES:
            self.code_box.addItem(f"{code}  {code_name(code)}", code)
        self.start_box = QDoubleSpinBox(self)
        self.duration_box = QDoubleSpinBox(self)
        for box in (self.start_box, self.duration_box):
            box.setDecimals(3)
            box.setSingleStep(0.25)
            box.setMaximum(1e6)
            box.setSuffix(" beats")
            box.setKeyboardTracking(False)
        self.duration_box.setMinimum(1.0 / GRID)
        form.addRow("Part", self.part_box)
        form.addRow("Symbol", self.code_box)
        form.addRow("Start", self.start_box)
        form.addRow("Duration", self.duration_box)
        self.part_box.activated.connect(self._changed)
        self.code_box.activated.connect(self._changed)
        self.start_box.valueChanged.connect(self._changed)
        self.duration_box.valueChanged.connect(self._changed)
        self.show_movement(None)

    def show_movement(self, m: Movement | None) -> None:
        """Show `m` (None: nothing or several selected; the fields are disabled)."""
        self.movement = m
        boxes = (self.part_box, self.code_box, self.start_box, self.duration_box)
        for box in boxes:
            box.blockSignals(True)
            box.setEnabled(m is not None)
        if m is not None:
            self.part_box.setCurrentIndex(self.part_box.findData(m.part))
            self.code_box.setCurrentIndex(self.code_box.findData(m.code))
            self.start_box.setValue(m.start)
            self.duration_box.setValue(m.duration)
        else:  # blank, not the last movement's (or a made-up) part, symbol and times
            self.part_box.setCurrentIndex(-1)
            self.code_box.setCurrentIndex(-1)
            self.start_box.clear()
            self.duration_box.clear()
        for box in boxes:
            box.blockSignals(False)

    def _changed(self, *_: object) -> None:
        old = self.movement
        if old is None:
            return
        new = Movement(
            self.part_box.currentData(),
            int(self.code_box.currentData()),
            self.start_box.value(),
            self.duration_box.value(),
        )
        if new != old:
            self.edited.emit(old, new)
