"""What a number from the input means when it is tiny: the one rule every reader applies.

Numbers are exact rationals as written (``1e-400`` is 10^-400, in a URDF, a YAML number and an
expression alike). A value that is not zero but smaller in magnitude than the smallest normal
double (2.2250738585072014e-308) cannot be held by the generated code: as a double it is 0 or a
subnormal with a few bits left, so a length, an axis component or an offset written that way would
silently vanish. Every reader refuses such a number (naming the field) instead of rounding it:
:func:`below_normal` is the test.
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction

#: The smallest positive normal double.
SMALLEST_NORMAL = Fraction(sys.float_info.min)


def below_normal(value: Fraction | float | int) -> bool:
    """True if ``value`` is not zero but smaller in magnitude than the smallest normal double."""
    if isinstance(value, float) and not math.isfinite(value):
        return False
    exact = value if isinstance(value, Fraction) else Fraction(value)
    return exact != 0 and abs(exact) < SMALLEST_NORMAL


def literal_below_normal(text: str) -> bool:
    """True if the decimal literal ``text`` (``1e-400``, ``-0.0``) is a nonzero value below the
    smallest normal double (read exactly: ``float`` would already have made it 0)."""
    try:
        exact = Fraction(text.replace("_", ""))
    except (ValueError, ZeroDivisionError):
        return False
    return below_normal(exact)
