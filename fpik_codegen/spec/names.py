"""Names from the input that become identifiers of generated code: shapes and reserved tables.

Every name is matched with :func:`re.fullmatch` (``$`` would also match before a trailing newline,
so ``"q1\\n"`` would pass). A joint or parameter name becomes a local variable of the generated
NumPy and C functions and a parameter a field of the C parameter struct, in a header that must
compile as C99, as gnu17 (which predefines ``linux`` and ``unix`` as macros) and as C++ (``new``,
``class`` are keywords there). Rather than renaming what the user wrote, a name that would break
any of these is refused (exit 2 naming the field), by one rule per source of identifiers:

- Python and C keywords (C89 to C23, with GNU's ``asm`` and ``typeof``) and C++ keywords;
- names the generated code uses itself (function arguments and locals, CSE temporaries ``x<k>``,
  the NumPy module's constants);
- names of the C library the generated code includes: ``<math.h>`` functions in all three
  precisions (a local variable shadowing one of gcc's built-in functions is a -Wshadow warning;
  glibc's other functions, ``j0`` or ``y1``, may be shadowed), glibc's ``signgam`` variable
  (shadowing a variable is a clang -Wshadow warning), typedefs and macros of
  ``<math.h>``, ``<stddef.h>`` (and, in C++, what ``<cmath>`` pulls in), macro prefixes ``M_``,
  ``FP_`` and ``E<X>``;
- macros compilers predefine outside strict ISO modes (``linux``, ``unix``, ``i386``, ...);
- names of the arm's own generated C symbols and macros (``<arm>_real``, ``<ARM>_N_JOINTS``,
  ``<ARM>_PARAMS_DEFAULT``, ``<arm>_<function>``): checked by the loader once the points and
  solvers, which name the functions, are known;
- every identifier the generated NumPy and C code itself declares or uses (its locals, struct
  fields, helper names: ``sc``, ``e0``..., ``st``, ``cfg``): :data:`GENERATED_IDENTIFIERS`, derived
  from the generated code (:mod:`.generated_identifiers`, checked by a test against freshly
  generated output), not listed by hand.

The arm, point and solver names are parts of composed names: ``<arm>_<function>`` in C and
``<arm>_casadi_position_<point>`` in CasADi, whose function names must be letters, digits and
single underscores between them (CasADi's ``Function::check_name``: no ``__``, a letter first).
So these names are lower-case words joined by single underscores (:data:`WORDS`): no ``__``, no
``_`` at the end (``bot_`` + ``_`` + ``pose`` would be ``bot__pose``), which every backend
accepts in every composition the generator makes.
"""

from __future__ import annotations

import keyword
import re

from fpik_codegen.catalogue import WORDS_PATTERN
from fpik_codegen.errors import SpecError, quote, type_name
from fpik_codegen.spec.generated_identifiers import IDENTIFIERS, NUMBERED

#: Lower-case words joined by single underscores: the shape of every name that is composed with
#: others into function and file names (arm, point and solver names), ASCII only.
WORDS = re.compile(WORDS_PATTERN)
WORDS_SHAPE = "lower-case words joined by single underscores, [a-z][a-z0-9]*(_[a-z0-9]+)*"
#: An arm name: prefixes file names, C symbols and CasADi function names.
ARM_NAME = WORDS
ARM_NAME_SHAPE = WORDS_SHAPE
#: A joint or parameter name (a local variable and a struct field, never part of a composed
#: name), ASCII only.
IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
IDENTIFIER_SHAPE = "[A-Za-z][A-Za-z0-9_]*"
#: A point or solver name (part of function names).
LOWER_IDENTIFIER = WORDS
LOWER_IDENTIFIER_SHAPE = WORDS_SHAPE
#: Longest name.
MAX_NAME = 64

#: Names the generated Python and C code uses itself (CSE temporaries are x0, x1, ...).
GENERATED_NAMES = frozenset(
    {"np", "q", "p", "pos", "jac", "out", "T", "J", "count", "i", "j", "k", "params", "shape"}
    | {"batch", "pi", "math", "self", "real"}
    # constants of the generated NumPy module
    | {"NAME", "N_JOINTS", "JOINT_NAMES", "JOINT_TYPES", "POINTS", "PARAMETERS", "JOINT_LIMITS"}
)
TEMPORARY = re.compile(r"x[0-9]+")
#: Every identifier of the generated code (outside the arm's own ``<arm>_``/``<ARM>_`` prefix),
#: derived from generated output, and the families ``<prefix><k>`` it numbers (``e0``, ``e1``...).
GENERATED_IDENTIFIERS = IDENTIFIERS
NUMBERED_FAMILY = re.compile("(?:" + "|".join(map(re.escape, NUMBERED)) + ")[0-9]+")

#: C keywords, C89 to C23, and GNU C's.
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if "
    "inline int long register restrict return short signed sizeof static struct switch typedef "
    "union unsigned void volatile while _Bool _Complex _Imaginary "
    "alignas alignof bool constexpr false nullptr static_assert thread_local true typeof "
    "typeof_unqual asm".split()
)
#: C++ keywords (C++23) and alternative tokens: the headers are also compiled as C++.
CXX_KEYWORDS = frozenset(
    "alignas alignof and and_eq asm auto bitand bitor bool break case catch char char8_t char16_t "
    "char32_t class compl concept const consteval constexpr constinit const_cast continue "
    "co_await co_return co_yield decltype default delete do double dynamic_cast else enum "
    "explicit export extern false float for friend goto if inline int long mutable namespace new "
    "noexcept not not_eq nullptr operator or or_eq private protected public register "
    "reinterpret_cast requires return short signed sizeof static static_assert static_cast "
    "struct switch template this thread_local throw true try typedef typeid typename union "
    "unsigned using virtual void volatile wchar_t while xor xor_eq".split()
)
#: Macros that gcc and clang predefine outside strict ISO modes (-std=gnu17, the default), on
#: the targets they support or supported.
PREDEFINED_MACROS = frozenset(
    "linux unix i386 i486 i586 i686 sun sparc mips vax pyr hp9000 hppa m68k mc68000 mc68020 "
    "ns32000 u3b u3b2 ibm032 gould sequent tahoe pdp11 interdata cpm bsd4_2 bsd4_3 BSD hpux sony "
    "encore m88k sgi host_mips MIPSEB MIPSEL sun3 sun4 sparclite powerpc PPC".split()
)
_MATH_FUNCTIONS = (
    "acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 expm1 frexp "
    "ilogb ldexp log log10 log1p log2 logb modf scalbn scalbln cbrt fabs hypot pow sqrt erf "
    "erfc lgamma tgamma ceil floor nearbyint rint lrint llrint round lround llround trunc fmod "
    "remainder remquo copysign nan nextafter nexttoward fdim fmax fmin fma isgreater "
    "isgreaterequal isless islessequal islessgreater isunordered "
    # classification macros of <math.h> (C99, and glibc's issubnormal in GNU modes)
    "isinf isnan fpclassify signbit isfinite isnormal issubnormal"
).split()
#: <math.h> and <stddef.h> names (functions in double, float and long double; typedefs,
#: variables and macros), and what <cmath> pulls into a C++ translation unit.
C_LIBRARY_NAMES = frozenset(
    {name + suffix for name in _MATH_FUNCTIONS for suffix in ("", "f", "l")}
    | {"size_t", "ptrdiff_t", "wchar_t", "max_align_t", "nullptr_t", "NULL", "offsetof"}
    | {"float_t", "double_t", "signgam", "errno", "assert", "math_errhandling"}
    | {"NAN", "INFINITY", "HUGE_VAL", "HUGE_VALF", "HUGE_VALL", "MAXFLOAT", "SNAN", "SNANF"}
    | {"SNANL", "MATH_ERRNO", "MATH_ERREXCEPT", "BIG_ENDIAN", "LITTLE_ENDIAN", "PDP_ENDIAN"}
    | {"BYTE_ORDER", "EXIT_FAILURE", "EXIT_SUCCESS", "RAND_MAX", "MB_CUR_MAX", "NFDBITS"}
    | {"FD_CLR", "FD_ISSET", "FD_SET", "FD_SETSIZE", "FD_ZERO", "WCONTINUED", "WEXITED"}
    | {"WEXITSTATUS", "WIFCONTINUED", "WIFEXITED", "WIFSIGNALED", "WIFSTOPPED", "WNOHANG"}
    | {"WNOWAIT", "WSTOPPED", "WSTOPSIG", "WTERMSIG", "WUNTRACED", "alloca"}
    | {f"{kind}{bits}" for kind in ("htobe", "htole") for bits in (16, 32, 64)}
    | {f"{end}{bits}toh" for end in ("be", "le") for bits in (16, 32, 64)}
)
C_MACRO_PREFIX = re.compile(r"(M_|FP_|E[A-Z0-9]).*")


def check_name(value: object, path: str, pattern: re.Pattern[str], shape: str) -> str:
    """``value`` if it is a string that matches ``pattern`` in full, else SpecError."""
    if not isinstance(value, str):
        raise SpecError(path, f"expected a name matching {shape}, got {type_name(value)}")
    if len(value) > MAX_NAME or not value.isascii() or pattern.fullmatch(value) is None:
        raise SpecError(
            path,
            f"invalid name {quote(value)}: must match {shape} (at most {MAX_NAME} characters)",
        )
    return value


def reserved(name: str, bare: bool = True) -> str | None:
    """Why ``name`` cannot be a joint or parameter name, or None if it can. ``bare=False``: a
    point or solver name, which the code uses only inside composed names (``position_<point>``,
    ``<arm>_<solver>_track``), so the identifiers of the generated code do not apply to it."""
    if keyword.iskeyword(name) or name in C_KEYWORDS or name in CXX_KEYWORDS:
        return "is a Python, C or C++ keyword"
    if name in GENERATED_NAMES or TEMPORARY.fullmatch(name):
        return "is reserved by the generated code"
    if name in C_LIBRARY_NAMES or C_MACRO_PREFIX.fullmatch(name):
        return "is reserved by the C library (<math.h>, <stddef.h>)"
    if name in PREDEFINED_MACROS:
        return "is a macro predefined by C compilers (gnu modes)"
    generated = name in GENERATED_IDENTIFIERS or (NUMBERED and NUMBERED_FAMILY.fullmatch(name))
    if bare and generated:
        return "is an identifier of the generated code"
    return None


def check_identifier(value: object, path: str, pattern: re.Pattern[str], shape: str) -> str:
    """A name that may become an identifier of generated code, else SpecError naming why (a
    name of the :data:`WORDS` shape, a point or solver, is only ever part of composed names)."""
    name = check_name(value, path, pattern, shape)
    reason = reserved(name, bare=pattern is not WORDS)
    if reason is not None:
        raise SpecError(path, f"name {quote(name)} {reason}")
    return name
