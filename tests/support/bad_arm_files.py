"""Bad arm files, each with the text its one-line refusal must contain: the CLI's refusal test
(tests/spec/test_bad_input.py) and the schema test (tests/spec/test_schema.py) share them."""

from __future__ import annotations

BASE = """\
name: arm
convention: standard
parameters: {L1: 1.5, L2: 0.8}
joints:
  - {name: q1, type: revolute, d: L1, a: 0, alpha: -pi/2}
  - {name: q2, type: revolute, d: 0, a: L2, alpha: 0}
  - {name: q3, type: revolute, d: 0, a: 0.5, alpha: 0}
"""

# (case id, file text, expected text in the one-line message)
CASES = [
    ("empty file", "", "empty file"),
    ("only a comment", "# nothing\n", "empty file"),
    ("not yaml", "name: [unclosed\n", "not valid YAML"),
    ("not a mapping", "- 1\n- 2\n", "expected the arm description as a mapping"),
    ("missing name", BASE.replace("name: arm\n", ""), "name: missing required key"),
    ("missing convention", BASE.replace("convention: standard\n", ""), "convention: missing"),
    ("missing joints", BASE.split("joints:")[0], "joints: missing required key"),
    ("bad name", BASE.replace("name: arm", "name: Arm-1"), "name: invalid name 'Arm-1'"),
    ("unknown convention", BASE.replace("standard", "standart"), "did you mean 'standard'"),
    ("unknown top key", BASE + "tools: {}\n", "tools: unknown key (did you mean 'tool'?)"),
    (
        "unknown joint key",
        BASE.replace("a: L2, alpha: 0}", "a: L2, alhpa: 0}"),
        "joints[1].alhpa: unknown key (did you mean 'alpha'?)",
    ),
    ("empty joints", BASE.split("joints:")[0] + "joints: []\n", "joints: at least one joint"),
    (
        "joints not a list",
        BASE.split("joints:")[0] + "joints: 3\n",
        "joints: expected joints as a list",
    ),
    (
        "wrong type",
        BASE.replace("a: 0.5", "a: [0.5]"),
        "joints[2].a: expected a number or an expression string, got list",
    ),
    ("boolean", BASE.replace("a: 0.5", "a: true"), "joints[2].a: expected a number, got a boolean"),
    ("non-finite number", BASE.replace("a: 0.5", "a: .inf"), "joints[2].a: number must be finite"),
    ("nan", BASE.replace("a: 0.5", "a: .nan"), "joints[2].a: number must be finite"),
    ("unknown name", BASE.replace("a: 0.5", "a: L3"), "joints[2].a: unknown name 'L3'"),
    ("bad syntax", BASE.replace("a: 0.5", "a: '0.5 +'"), "joints[2].a: cannot parse"),
    ("division by zero", BASE.replace("a: 0.5", "a: 1/0"), "joints[2].a: division by zero"),
    (
        "joint type",
        BASE.replace("type: revolute, d: 0, a: 0.5", "type: rotary, d: 0, a: 0.5"),
        "joints[2].type: expected one of revolute, prismatic",
    ),
    (
        "theta on revolute",
        BASE.replace("a: 0.5, alpha: 0}", "a: 0.5, alpha: 0, theta: 0.1}"),
        "joints[2].theta: a revolute joint's theta is its variable: use offset",
    ),
    (
        "d on prismatic",
        BASE.replace("type: revolute, d: 0, a: 0.5", "type: prismatic, d: 0, a: 0.5"),
        "joints[2].d: a prismatic joint's d is its variable: use offset",
    ),
    (
        "limits reversed",
        BASE.replace("a: 0.5, alpha: 0}", "a: 0.5, alpha: 0, limits: [1, -1]}"),
        "joints[2].limits: lower limit 1 must be below upper limit -1",
    ),
    (
        "limits equal",
        BASE.replace("a: 0.5, alpha: 0}", "a: 0.5, alpha: 0, limits: [pi, pi]}"),
        "joints[2].limits: lower limit",
    ),
    (
        "limits length",
        BASE.replace("a: 0.5, alpha: 0}", "a: 0.5, alpha: 0, limits: [1]}"),
        "joints[2].limits: expected [lower, upper], got 1 values",
    ),
    (
        "duplicate joint names",
        BASE.replace("name: q3", "name: q1"),
        "joints[2].name: duplicate joint name 'q1' (also joints[0])",
    ),
    (
        "duplicate yaml keys",
        BASE + "tool: {xyz: [0, 0, 0]}\ntool: {xyz: [0, 0, 1]}\n",
        "duplicate key 'tool'",
    ),
    (
        "parameter named like a joint",
        BASE.replace("{L1: 1.5, L2: 0.8}", "{L1: 1.5, L2: 0.8, q2: 1.0}"),
        "parameters.q2: parameter has the same name as joint 'q2'",
    ),
    (
        "reserved name",
        BASE.replace("name: q1", "name: x0"),
        "joints[0].name: name 'x0' is reserved",
    ),
    ("reserved batch", BASE.replace("name: q1", "name: batch"), "name 'batch' is reserved"),
    (
        "C math function name",
        BASE.replace("{L1: 1.5, L2: 0.8}", "{L1: 1.5, L2: 0.8, exp: 1.0}"),
        "parameters.exp: name 'exp' is reserved by the C library",
    ),
    ("C macro name", BASE.replace("name: q1", "name: M_PI"), "name 'M_PI' is reserved by the C"),
    ("C NULL", BASE.replace("name: q1", "name: 'NULL'"), "joints[0].name: name 'NULL' is reserved"),
    (
        "point names collide",
        BASE + "points:\n  x: {frame: 2}\n  jacobian_x: {frame: 1}\n",
        "points.jacobian_x: generated function name 'position_jacobian_x' collides with points.x",
    ),
    (
        "solver and point names collide",
        BASE + "points:\n  tool_solve: {frame: 2}\nsolvers:\n  position_tool: {points: [tool]}\n",
        "solvers.position_tool: generated function name 'position_tool_solve' collides with "
        "points.tool_solve",
    ),
    (
        "solver's turned sin/cos and point names collide",
        BASE + "points:\n  trig: {frame: 2}\nsolvers:\n  position: {points: [tool]}\n",
        "solvers.position: generated function name 'position_trig' collides with points.trig",
    ),
    (
        "solver named like the arm-level runtime",
        BASE + "solvers:\n  fp: {points: [tool]}\n",
        "solvers.fp: generated function name 'fp_solve' collides with a name of the generated code",
    ),
    (
        "keyword name",
        BASE.replace("name: q1", "name: for"),
        "joints[0].name: name 'for' is a Python",
    ),
    (
        "point on missing frame",
        BASE + "points:\n  tip: {frame: 4}\n",
        "points.tip.frame: frame 4 does not exist (frames: 0..3 or 'tool')",
    ),
    (
        "point frame type",
        BASE + "points:\n  tip: {frame: world}\n",
        "points.tip.frame: expected a frame",
    ),
    (
        "point offset length",
        BASE + "points:\n  tip: {frame: 2, offset: [0, 1]}\n",
        "points.tip.offset: expected 3 values, got 2",
    ),
    (
        "solver on missing point",
        BASE + "solvers:\n  s: {points: [tool, elbw]}\n",
        "solvers.s.points[1]: unknown point 'elbw'",
    ),
    (
        "solver variant",
        BASE + "solvers:\n  s: {points: [tool], variant: inverse}\n",
        "solvers.s.variant: expected one of transposed, plain",
    ),
    (
        "plain solver not square",
        BASE
        + "points:\n  elbow: {frame: 2}\nsolvers:\n  s: {points: [tool, elbow], variant: plain}\n",
        "solvers.s.variant: the plain variant needs a square task",
    ),
    (
        "solver weights count",
        BASE + "solvers:\n  s: {points: [tool], weights: [1, 2]}\n",
        "solvers.s.weights: expected one weight per point (1), got 2",
    ),
    (
        "solver weight sign",
        BASE + "solvers:\n  s: {points: [tool], weights: [-1]}\n",
        "solvers.s.weights[0]: weight must be positive",
    ),
    ("base key", BASE + "base: {xyz: [0, 0, 0], rot: [0, 0, 0]}\n", "base.rot: unknown key"),
    ("tool rpy length", BASE + "tool: {rpy: [0, 0]}\n", "tool.rpy: expected 3 values, got 2"),
    (
        "python tag",
        BASE + "tool: !!python/object/apply:os.system ['echo pwned > pwned.txt']\n",
        "not valid YAML",
    ),
    (
        "import in expression",
        BASE.replace("a: 0.5", "a: \"__import__('os').system('echo pwned > pwned.txt')\""),
        "joints[2].a: function",
    ),
    (
        "attribute in expression",
        BASE.replace("a: 0.5", "a: '(1).__class__'"),
        "joints[2].a: Attribute not allowed",
    ),
    (
        "lambda in expression",
        BASE.replace("a: 0.5", "a: 'lambda: 1'"),
        "joints[2].a: Lambda not allowed",
    ),
    ("huge power", BASE.replace("a: 0.5", "a: '9**9**9'"), "joints[2].a: exponent larger than"),
    (
        "parameter not a number",
        BASE.replace("{L1: 1.5, L2: 0.8}", "{L1: 1.5, L2: abc}"),
        "parameters.L2: unknown name 'abc'",
    ),
]
