"""Name lists of the library's enums (from the native module, so that
Python never hard-codes them)."""

from __future__ import annotations

from typing import Tuple

from . import _parvo

#: Texture layer modes (what a layer drives), as in scene files.
TEXTURE_MODES: Tuple[str, ...] = tuple(_parvo.TEXTURE_MODES)
#: Texture filters, cheapest first.
FILTERS: Tuple[str, ...] = tuple(_parvo.FILTERS)
#: Wrap modes.
WRAPS: Tuple[str, ...] = tuple(_parvo.WRAPS)
#: Procedural texture kinds.
PROCEDURAL_KINDS: Tuple[str, ...] = tuple(_parvo.PROCEDURAL_KINDS)
#: False-colour views of the texture pipeline (``render(..., debug=...)``).
DEBUG_VIEWS: Tuple[str, ...] = tuple(_parvo.DEBUG_VIEWS)
