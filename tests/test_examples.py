"""Every DH example arm's generated NumPy module against the independent DH product and finite
differences (the URDF examples have their own oracles: tests/spec/test_urdf.py)."""

from __future__ import annotations

import numpy as np
import pytest
from support.dh_reference import (
    FloatArray,
    Points,
    RefArm,
    angular_velocity_jacobian,
    central_difference,
)
from support.example_arms import EXAMPLES
from support.paths import DH_EXAMPLE_NAMES, GENERATED

import fpik_codegen

#: the loaded module, its reference arm and points, and 25 random configurations
Example = tuple[fpik_codegen.Kinematics, RefArm, Points, FloatArray]


def test_every_example_has_an_independent_reference() -> None:
    assert sorted(EXAMPLES) == DH_EXAMPLE_NAMES


@pytest.fixture(scope="module", params=DH_EXAMPLE_NAMES)
def example(request: pytest.FixtureRequest) -> Example:
    name: str = request.param
    kin = fpik_codegen.load(GENERATED / name)
    ref, points = EXAMPLES[name]
    rng = np.random.default_rng(DH_EXAMPLE_NAMES.index(name))
    configs = rng.uniform(-np.pi, np.pi, size=(25, kin.n_joints))
    return kin, ref, points, configs


def test_points_are_the_ones_of_the_reference(example: Example) -> None:
    kin, _, points, _ = example
    assert set(kin.points) == set(points)


def test_pose_equals_dh_product(example: Example) -> None:
    kin, ref, _, configs = example
    expected = np.array([ref.tool_pose(q) for q in configs])
    np.testing.assert_allclose(kin.pose(configs), expected, rtol=0, atol=1e-13)


def test_point_positions_equal_dh_product(example: Example) -> None:
    kin, ref, points, configs = example
    for name, (frame, offset) in points.items():
        expected = np.array([ref.point(q, frame, offset) for q in configs])
        np.testing.assert_allclose(kin.position(configs, name), expected, rtol=0, atol=1e-13)


def test_jacobians_equal_central_differences_of_positions(example: Example) -> None:
    kin, _, points, configs = example
    for name in points:

        def position(x: FloatArray, n: str = name) -> FloatArray:
            return kin.position(x, n)

        for q in configs[:10]:
            numeric = central_difference(position, q)
            np.testing.assert_allclose(kin.jacobian(q, name), numeric, rtol=0, atol=1e-8)


def test_position_jacobian_returns_both_consistently(example: Example) -> None:
    kin, _, points, configs = example
    for name in points:
        pos, jac = kin.position_jacobian(configs, name)
        np.testing.assert_array_equal(pos, kin.position(configs, name))
        np.testing.assert_allclose(jac, kin.jacobian(configs, name), rtol=0, atol=1e-15)


def test_geometric_jacobian_linear_rows_are_tool_velocity(example: Example) -> None:
    kin, ref, _, configs = example
    for q in configs[:10]:
        numeric = central_difference(lambda x: ref.tool_pose(x)[:3, 3], q)
        np.testing.assert_allclose(kin.geometric_jacobian(q)[:3], numeric, rtol=0, atol=1e-8)


def test_geometric_jacobian_angular_rows_are_tool_angular_velocity(example: Example) -> None:
    kin, ref, _, configs = example
    for q in configs[:10]:
        numeric = angular_velocity_jacobian(ref.tool_pose, q)
        np.testing.assert_allclose(kin.geometric_jacobian(q)[3:], numeric, rtol=0, atol=1e-8)


@pytest.mark.parametrize("batch", [(), (4,), (2, 3)])
def test_functions_broadcast_over_leading_batch_dimensions(
    example: Example, batch: tuple[int, ...]
) -> None:
    kin, _, _, configs = example
    n = kin.n_joints
    q = configs[: int(np.prod(batch, dtype=int))].reshape(*batch, n)
    assert kin.position(q).shape == (*batch, 3)
    assert kin.jacobian(q).shape == (*batch, 3, n)
    assert kin.pose(q).shape == (*batch, 4, 4)
    assert kin.geometric_jacobian(q).shape == (*batch, 6, n)
    flat = kin.position(q.reshape(-1, n)).reshape(*batch, 3)
    np.testing.assert_array_equal(kin.position(q), flat)
