"""Parameter editor: every NavParams section and SimParams field, grouped, with units and ranges,
and a Method tab with the selected method's own parameters (scenario.method_params[method]).

Editors validate as the user types (a bad value turns the editor red and the message line names
the field); nothing is applied until Apply, which rebuilds the frozen parameter sets, runs their
own `validate()` (cross-field rules such as min < max range) and emits
`sigParametersChanged(nav_params, sim_params, method_params)`. The main window stores them with
the scenario.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QScrollArea,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from app.panels.param_specs import (
    METHOD_SECTION,
    NAV_SECTIONS,
    SECTION_TITLES,
    SIM_SECTION,
    ParamSpec,
    ParamValueError,
    all_specs,
    method_params_with,
    method_specs,
    method_value,
)
from nav.params import NavParams
from sim.params import SimParams

_ERROR_STYLE = "QLineEdit { border: 2px solid #d62728; background: #fde8e8; }"
_MESSAGE_STYLE = "color: #d62728; font-weight: bold;"


class ParametersPanel(QWidget):
    """Editable view of a (NavParams, SimParams) pair and of one method's own parameter set.

    Signals: sigParametersChanged(object nav_params, object sim_params, object method_params)
    on a successful apply(); method_params is the scenario's whole {method name: set} dict,
    the shown method's set replaced (a method without parameters of its own: unchanged).
    """

    sigParametersChanged = Signal(object, object, object)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._nav = NavParams()
        self._sim = SimParams()
        self._method: str | None = None  # the method whose own parameters the Method tab shows
        self._method_params: dict[str, Any] = {}  # the scenario's, by method name
        self._specs: dict[str, ParamSpec] = {}
        self._editors: dict[str, QLineEdit | QCheckBox] = {}
        self._errors: dict[str, str] = {}
        # key -> (text shown at load, stored value): an editor still showing that text keeps the
        # stored value exactly (6-digit degree text would otherwise round radians).
        self._loaded: dict[str, tuple[str, Any]] = {}

        self.tabs = QTabWidget()
        self.message = QLabel("")
        self.message.setWordWrap(True)
        self.message.setStyleSheet(_MESSAGE_STYLE)
        self.apply_button = QPushButton("Apply")
        self.apply_button.setToolTip("Validate all values and use them for the next run")
        self.revert_button = QPushButton("Revert")
        self.revert_button.setToolTip("Discard edits: show the scenario's values again")
        self.apply_button.clicked.connect(self.apply)
        self.revert_button.clicked.connect(self.revert)

        buttons = QHBoxLayout()
        buttons.addStretch(1)
        buttons.addWidget(self.revert_button)
        buttons.addWidget(self.apply_button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addWidget(self.tabs, 1)
        layout.addWidget(self.message)
        layout.addLayout(buttons)
        self._build()
        self._load_values()

    # ----- public API -------------------------------------------------------------------
    def set_scenario(self, scenario: Any) -> None:
        """Show `scenario.nav`, `scenario.sim` and its method's own parameters (discarding
        unapplied edits)."""
        self._show(scenario.nav, scenario.sim, getattr(scenario, "method", None),
                   getattr(scenario, "method_params", None) or {})

    def set_params(self, nav: NavParams, sim: SimParams) -> None:
        self._show(nav, sim, self._method, self._method_params)

    def set_method(self, method: str | None, method_params: dict[str, Any]) -> None:
        """Show `method`'s own parameters, from `method_params` (the scenario's dict; a method
        missing there shows its defaults). The same method and sets again: nothing is redone
        (the window calls this on every reset, and at "max" those come every few frames)."""
        if method == self._method and method_params == self._method_params:
            return
        self._show(self._nav, self._sim, method, method_params)

    def params(self) -> tuple[NavParams, SimParams]:
        """The last loaded or applied parameters (not the unapplied edits)."""
        return self._nav, self._sim

    def method_params(self) -> dict[str, Any]:
        """The last loaded or applied {method name: own parameter set} (a copy)."""
        return dict(self._method_params)

    @property
    def method(self) -> str | None:
        """The method whose parameters the Method tab shows."""
        return self._method

    def editor(self, key: str) -> QLineEdit | QCheckBox:
        """The editor of "section.field", e.g. editor("vfh.threshold")."""
        return self._editors[key]

    def spec(self, key: str) -> ParamSpec:
        return self._specs[key]

    def errors(self) -> dict[str, str]:
        """Current per-field errors of the typed text: key -> message."""
        return dict(self._errors)

    def apply(self) -> tuple[NavParams, SimParams] | None:
        """Parse every editor, validate, store and emit; None (and a message) if anything is bad."""
        values: dict[str, dict[str, Any]] = {}
        self._errors.clear()
        for key, spec in self._specs.items():
            if self._in_unused_set(key):
                continue  # the set becomes None: what its greyed-out fields say is moot
            try:
                value = self._read(spec)
            except ParamValueError as exc:
                self._errors[key] = str(exc)
                continue
            values.setdefault(spec.section, {})[spec.name] = value
        for key in self._specs:
            self._mark(key)
        if self._errors:
            self._show_errors()
            return None
        try:
            nav = dataclasses.replace(self._nav, **{
                section: dataclasses.replace(getattr(self._nav, section), **values.get(section, {}))
                for section in NAV_SECTIONS})
            nav.validate()
        except ValueError as exc:
            self._set_message(f"Not applied: {exc}")
            return None
        try:
            sim = dataclasses.replace(self._sim, **values.get(SIM_SECTION, {}))
            sim.validate()
        except ValueError as exc:
            self._set_message(f"Not applied: sim.{exc}")
            return None
        method_params = dict(self._method_params)
        shown = self._shown_method_params()
        if shown is not None:
            try:
                changed = method_params_with(shown, values.get(METHOD_SECTION, {}))
                changed.validate()
            except (ValueError, TypeError) as exc:
                self._set_message(f"Not applied: method_params.{self._method}.{exc}")
                return None
            method_params[self._method] = changed
        self._nav, self._sim, self._method_params = nav, sim, method_params
        self._set_message("")
        self.sigParametersChanged.emit(nav, sim, method_params)
        return nav, sim

    def revert(self) -> None:
        self._load_values()

    def cleanup(self) -> None:
        """Disconnect this panel's outgoing signal (the main window calls it before closing)."""
        try:
            self.sigParametersChanged.disconnect()
        except (RuntimeError, TypeError):
            pass  # nothing was connected

    # ----- building -----------------------------------------------------------------------
    def _show(self, nav: NavParams, sim: SimParams, method: str | None,
              method_params: dict[str, Any]) -> None:
        if not isinstance(nav, NavParams):
            raise TypeError(f"nav: expected NavParams, got {type(nav).__name__}")
        if not isinstance(sim, SimParams):
            raise TypeError(f"sim: expected SimParams, got {type(sim).__name__}")
        if not isinstance(method_params, dict):
            raise TypeError(f"method_params: expected a dict, got {type(method_params).__name__}")
        before = self._spec_keys()
        self._nav, self._sim = nav, sim
        self._method, self._method_params = method, dict(method_params)
        if self._spec_keys() != before or not self._specs:
            self._build()
        self._load_values()

    def _shown_method_params(self) -> Any | None:
        """The Method tab's set: the scenario's for the method, else the method's defaults;
        None for a method without parameters of its own (or none chosen)."""
        if self._method is None:
            return None
        from nav.methods.base import UnknownMethodError, method_class

        try:
            params_class = method_class(self._method).params_class
        except (UnknownMethodError, TypeError):
            return None
        if params_class is None:
            return None
        given = self._method_params.get(self._method)
        return given if isinstance(given, params_class) else params_class()

    def _all_specs(self) -> dict[str, list[ParamSpec]]:
        specs = all_specs(self._nav, self._sim)
        shown = self._shown_method_params()
        if shown is not None:
            specs[METHOD_SECTION] = method_specs(shown)
        return specs

    def _spec_keys(self) -> tuple[Any, ...]:
        return (self._method, tuple((section, tuple(spec.key for spec in specs))
                                    for section, specs in self._all_specs().items()))

    def _build(self) -> None:
        self.tabs.clear()
        self._specs.clear()
        self._editors.clear()
        self._errors.clear()
        self._loaded.clear()
        for section, specs in self._all_specs().items():
            form_widget = QWidget()
            form = QFormLayout(form_widget)
            form.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.AllNonFixedFieldsGrow)
            for spec in specs:
                editor = self._make_editor(spec)
                unit = f" [{spec.unit}]" if spec.unit else ""
                label = QLabel(f"{spec.label}{unit}")
                label.setToolTip(spec.tooltip)
                form.addRow(label, editor)
                self._specs[spec.key] = spec
                self._editors[spec.key] = editor
            scroll = QScrollArea()
            scroll.setWidgetResizable(True)
            scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
            scroll.setWidget(form_widget)
            title = SECTION_TITLES.get(section, section)
            if section == METHOD_SECTION:
                title = f"{title}: {self._method}"
            self.tabs.addTab(scroll, title)

    def _make_editor(self, spec: ParamSpec) -> QLineEdit | QCheckBox:
        if spec.kind in ("bool", "present"):
            box = QCheckBox()
            box.setToolTip(spec.tooltip)
            if spec.kind == "present":  # an unused set's fields are greyed out
                box.toggled.connect(lambda _on, key=spec.key: self._enable_nested(key))
            return box
        edit = QLineEdit()
        edit.setToolTip(spec.tooltip)
        placeholder = spec.describe_range() or ("empty = default" if spec.optional else "")
        if spec.optional:
            placeholder = f"{placeholder} (empty = none)".strip()
        edit.setPlaceholderText(placeholder)
        # Validate as typed: textEdited fires for user edits only, not for programmatic loads.
        edit.textEdited.connect(lambda _text, key=spec.key: self._validate_one(key))
        return edit

    def _load_values(self) -> None:
        self._errors.clear()
        shown = self._shown_method_params()
        for key, spec in self._specs.items():
            if spec.section == METHOD_SECTION:
                value = method_value(shown, spec.name)
            else:
                section = (self._sim if spec.section == SIM_SECTION
                           else getattr(self._nav, spec.section))
                value = getattr(section, spec.name)
            editor = self._editors[key]
            editor.blockSignals(True)
            if isinstance(editor, QCheckBox):
                editor.setChecked(value is not None if spec.kind == "present" else bool(value))
            else:
                text = spec.format_value(value)
                self._loaded[key] = (text, value)
                editor.setText(text)
                editor.setCursorPosition(0)
            editor.blockSignals(False)
            self._mark(key)
        for key, spec in self._specs.items():
            if spec.kind == "present":
                self._enable_nested(key)
        self._set_message("")

    def _in_unused_set(self, key: str) -> bool:
        return any(key.startswith(other + ".") and not self._editors[other].isChecked()
                   for other, spec in self._specs.items() if spec.kind == "present")

    def _enable_nested(self, key: str) -> None:
        """The fields of an optional set (key "method.plan": "method.plan.*") are editable
        only while its check box says it is used."""
        used = self._editors[key].isChecked()
        for other, editor in self._editors.items():
            if other.startswith(key + "."):
                editor.setEnabled(used)

    # ----- validation ---------------------------------------------------------------------
    def _read(self, spec: ParamSpec) -> Any:
        editor = self._editors[spec.key]
        if isinstance(editor, QCheckBox):
            return editor.isChecked()
        loaded = self._loaded.get(spec.key)
        if loaded is not None and editor.text() == loaded[0]:
            return loaded[1]
        return spec.parse(editor.text())

    def _validate_one(self, key: str) -> None:
        try:
            self._read(self._specs[key])
        except ParamValueError as exc:
            self._errors[key] = str(exc)
        else:
            self._errors.pop(key, None)
        self._mark(key)
        self._show_errors()

    def _mark(self, key: str) -> None:
        editor = self._editors[key]
        if isinstance(editor, QLineEdit):
            editor.setStyleSheet(_ERROR_STYLE if key in self._errors else "")

    def _show_errors(self) -> None:
        if not self._errors:
            self._set_message("")
            return
        first = next(iter(self._errors.values()))
        more = len(self._errors) - 1
        self._set_message(first + (f"  (+{more} more)" if more else ""))
        # Jump to the tab of the first bad field so the red editor is visible.
        section = next(iter(self._errors)).split(".", 1)[0]
        titles = [self.tabs.tabText(i) for i in range(self.tabs.count())]
        title = SECTION_TITLES.get(section, section)
        if title in titles:
            self.tabs.setCurrentIndex(titles.index(title))

    def _set_message(self, text: str) -> None:
        self.message.setText(text)
        self.message.setVisible(bool(text))
        self.apply_button.setEnabled(not self._errors)


__all__ = ["ParametersPanel"]
