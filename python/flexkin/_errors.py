"""Naming the argument in errors raised while the native module converts arguments.

pyo3 converts each argument of a native call before the call runs; the scalar converters of the
native module (``crates/flexkin-py/src/arrays.rs``) raise the package's errors, and pyo3 then
adds the note ``while processing '<argument>'`` to the exception. :func:`_install_argument_names`
makes :class:`flexkin.FlexkinError` fold that note into the message, so that ``str(error)``
names the argument (``argument 'n_elements': must be a non-negative integer, got -1``).
"""

from __future__ import annotations

import re

from flexkin import _native

_NOTE = re.compile(r"^while processing '([^']+)'$")


def _add_note(self: BaseException, note: str) -> None:
    base_add_note = getattr(BaseException, "add_note", None)
    if base_add_note is not None:
        base_add_note(self, note)
    else:  # Python 3.10: no add_note, keep the notes as 3.11 would
        notes = list(getattr(self, "__notes__", []))
        notes.append(note)
        self.__notes__ = notes
    m = _NOTE.match(note)
    if m and self.args and isinstance(self.args[0], str):
        prefix = f"argument '{m.group(1)}'"
        if not self.args[0].startswith(prefix):
            self.args = (f"{prefix}: {self.args[0]}",) + tuple(self.args[1:])


def _install_argument_names() -> None:
    """Installs the note folding on :class:`flexkin.FlexkinError` (and so every subclass)."""
    setattr(_native.FlexkinError, "add_note", _add_note)
