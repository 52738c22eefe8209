"""Analytic grasp quality: grasp matrix by hand, force closure of simple grasps, and epsilon /
volume against an independent wrench construction, hull and linear program."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from grasplens.quality import (
    QualityError,
    analytic_quality,
    cone_wrenches,
    contact_frames,
    grasp_matrix,
    quality_table,
)

ORIGIN = np.zeros(3)


def sphere_grasp(directions, radius=1.0, centre=ORIGIN):
    """Contacts on a sphere at unit ``directions`` with normals pointing into it (to the centre)."""
    d = np.asarray(directions, dtype=float)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    return centre + radius * d, -d


def equator(m, phase=0.0):
    a = phase + 2 * np.pi * np.arange(m) / m
    return np.stack([np.cos(a), np.sin(a), np.zeros(m)], axis=1)


TETRAHEDRON = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)


def test_grasp_matrix_of_one_contact_by_hand():
    # p = (1, 0, 0), n = (-1, 0, 0) (into the unit sphere), c = 0, r = 1.
    # |n_x| >= 0.9 so a = e_y: t1 = e_y, t2 = n × t1 = (0, 0, -1); R = [t1 t2 n].
    # Torque rows p × t1 = (0, 0, 1), p × t2 = (0, 1, 0), p × n = 0.
    g = grasp_matrix([[1.0, 0, 0]], [[-1.0, 0, 0]], ORIGIN)
    expected = [
        [0, 0, -1],
        [1, 0, 0],
        [0, -1, 0],
        [0, 0, 0],
        [0, 1, 0],
        [1, 0, 0],
    ]
    assert g.shape == (6, 3)
    assert_allclose(g, expected, atol=1e-15)


def test_grasp_matrix_torque_scale_and_shape():
    p, n = sphere_grasp(TETRAHEDRON, radius=0.05)
    g = grasp_matrix(p, n, ORIGIN)
    assert g.shape == (6, 12)
    # Default r = max contact distance = 0.05: the torque rows are those of a unit sphere.
    g_unit = grasp_matrix(p / 0.05, n, ORIGIN)
    assert_allclose(g, g_unit, atol=1e-12)
    assert_allclose(grasp_matrix(p, n, ORIGIN, radius=0.1)[3:], g[3:] / 2, atol=1e-12)


@given(st.lists(st.tuples(*[st.floats(-1, 1)] * 3), min_size=1, max_size=6))
def test_contact_frames_are_right_handed_with_the_normal_last(vectors):
    n = np.array(vectors)
    n = n[np.linalg.norm(n, axis=1) > 1e-3]
    if len(n) == 0:
        return
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    r = contact_frames(n)
    assert_allclose(r.transpose(0, 2, 1) @ r, np.broadcast_to(np.eye(3), r.shape), atol=1e-12)
    assert_allclose(np.linalg.det(r), 1.0, atol=1e-12)
    assert_allclose(r[:, :, 2], n, atol=1e-12)


@pytest.mark.parametrize("mu", [0.0, 0.3, 1.0, 5.0])
def test_two_antipodal_contacts_never_reach_force_closure_in_3d(mu):
    # Whatever the friction, two point contacts cannot resist torsion about their common line.
    p, n = sphere_grasp([[1, 0, 0], [-1, 0, 0]])
    q = analytic_quality(p, n, ORIGIN, mu=mu)
    assert q.epsilon == 0.0
    assert q.gws_volume == 0.0
    assert not q.force_closure
    assert "degenerate" in q.reason


@pytest.mark.parametrize("directions", [equator(3), TETRAHEDRON], ids=["equator3", "tetra"])
def test_symmetric_grasps_need_friction(directions):
    p, n = sphere_grasp(directions, radius=0.04, centre=np.array([0.1, -0.2, 0.3]))
    c = np.array([0.1, -0.2, 0.3])
    with_friction = analytic_quality(p, n, c, mu=0.5)
    assert with_friction.force_closure
    assert with_friction.epsilon > 0.05
    assert with_friction.gws_volume > 0
    assert with_friction.reason is None
    # Frictionless normals all pass through the centre: no torque at all.
    frictionless = analytic_quality(p, n, c, mu=0.0)
    assert frictionless.epsilon == 0.0
    assert not frictionless.force_closure


def test_more_friction_gives_a_larger_epsilon():
    p, n = sphere_grasp(TETRAHEDRON)
    eps = [analytic_quality(p, n, ORIGIN, mu=mu).epsilon for mu in (0.2, 0.5, 1.0)]
    assert eps[0] < eps[1] < eps[2]


def test_sigma_min_and_isotropy():
    p, n = sphere_grasp(equator(3))
    q = analytic_quality(p, n, ORIGIN)
    sigma = np.linalg.svd(grasp_matrix(p, n, ORIGIN), compute_uv=False)
    assert_allclose(q.sigma_min, sigma[5])
    assert_allclose(q.isotropy, sigma[5] / sigma[0])
    one = analytic_quality(p[:1], n[:1], ORIGIN)  # 6 x 3: rank 3 at most
    assert one.sigma_min == 0.0 and one.isotropy == 0.0


def test_no_contacts_is_a_reason_not_an_error():
    q = analytic_quality(np.zeros((0, 3)), np.zeros((0, 3)), ORIGIN)
    assert (q.epsilon, q.gws_volume, q.force_closure) == (0.0, 0.0, False)
    assert math.isnan(q.sigma_min)
    assert q.reason == "no contacts"


def test_one_sided_grasp_is_not_force_closure_and_says_so():
    # Four contacts on the +x cap of a unit sphere: with mu = 0.5 every cone edge still pushes
    # towards -x, so nothing can push the object towards +x; the GWS is full-dimensional though.
    p, n = sphere_grasp([[1, 0, 0], [1, 0.5, 0], [1, 0, 0.5], [1, -0.5, -0.5]])
    q = analytic_quality(p, n, ORIGIN, mu=0.5)
    assert q.epsilon == 0.0 and not q.force_closure
    assert q.gws_volume > 0
    assert "not force closure" in q.reason


# --- independent reference ---------------------------------------------------------------


def reference_wrenches(p, n, c, mu, k):
    """The GWS points built contact by contact, edge by edge, with explicit cross products."""
    r = max(np.linalg.norm(pi - c) for pi in p)
    out = []
    for pi, ni in zip(p, n, strict=True):
        a = np.array([1.0, 0, 0]) if abs(ni[0]) < 0.9 else np.array([0, 1.0, 0])
        t1 = a - np.dot(a, ni) * ni
        t1 = t1 / np.linalg.norm(t1)
        t2 = np.cross(ni, t1)
        for j in range(k):
            th = 2 * math.pi * j / k
            f = ni + mu * (math.cos(th) * t1 + math.sin(th) * t2)
            out.append(np.concatenate([f, np.cross(pi - c, f) / r]))
    return np.array(out)


def ray_length(w, u):
    """max t such that t·u is in conv(w), by linear programming (independent of Qhull facets)."""
    m = len(w)
    # variables: lambda (m), t; maximise t s.t. w^T lambda - t u = 0, sum lambda = 1.
    a_eq = np.zeros((7, m + 1))
    a_eq[:6, :m] = w.T
    a_eq[:6, m] = -u
    a_eq[6, :m] = 1
    b_eq = np.zeros(7)
    b_eq[6] = 1
    cost = np.zeros(m + 1)
    cost[m] = -1
    res = linprog(cost, A_eq=a_eq, b_eq=b_eq, bounds=[(0, None)] * m + [(None, None)])
    assert res.status == 0
    return res.x[m]


contact_sets = st.tuples(
    st.integers(3, 5),  # contacts
    st.floats(0.3, 1.0),  # mu
    st.integers(0, 2**31 - 1),  # seed
)


@settings(max_examples=12, deadline=None)
@given(contact_sets)
def test_epsilon_and_volume_agree_with_an_independent_computation(params):
    m, mu, seed = params
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(m, 3))
    p, n = sphere_grasp(d, radius=0.05)
    # Tilt the normals a little so they no longer all meet at the centre.
    n = n + 0.2 * rng.normal(size=n.shape)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    c = 0.01 * rng.normal(size=3)
    k = 6

    w = reference_wrenches(p, n, c, mu, k)
    assert_allclose(np.sort(cone_wrenches(p, n, c, mu=mu, n_edges=k), axis=0), np.sort(w, axis=0))
    q = analytic_quality(p, n, c, mu=mu, n_edges=k)

    hull = ConvexHull(w)
    assert_allclose(q.gws_volume, hull.volume, rtol=1e-9)
    # Origin inside <=> every facet has it on its inner side.
    inside = bool(np.all(hull.equations[:, -1] < -1e-9))
    assert q.force_closure == inside
    if not inside:
        assert q.epsilon == 0.0
        return
    # Along the closest facet's normal the ray leaves the hull exactly at epsilon ...
    closest = np.argmax(hull.equations[:, -1])
    u = hull.equations[closest, :6]
    assert_allclose(ray_length(w, u), q.epsilon, rtol=1e-6, atol=1e-9)
    # ... and in no direction does it leave any sooner (the ball of radius epsilon is inside).
    for v in rng.normal(size=(10, 6)):
        assert ray_length(w, v / np.linalg.norm(v)) >= q.epsilon - 1e-8


@settings(max_examples=10, deadline=None)
@given(st.floats(0.01, 10.0), st.integers(0, 1000))
def test_epsilon_does_not_depend_on_object_size(scale, seed):
    # With the default torque scale (max contact distance) a grasp scaled up keeps its epsilon.
    rng = np.random.default_rng(seed)
    p, n = sphere_grasp(rng.normal(size=(4, 3)))
    c = 0.1 * rng.normal(size=3)
    a = analytic_quality(p, n, c, mu=0.6)
    b = analytic_quality(scale * p, n, scale * c, mu=0.6)
    assert_allclose(b.epsilon, a.epsilon, rtol=1e-7, atol=1e-12)
    assert_allclose(b.gws_volume, a.gws_volume, rtol=1e-7, atol=1e-15)


# --- batch ----------------------------------------------------------------------------------


def test_quality_table_never_raises_for_a_bad_row():
    good_p, good_n = sphere_grasp(TETRAHEDRON, radius=0.03)
    df = pd.DataFrame(
        {
            "hypothesis_id": [0, 1, 2, 3, 4, 5],
            "object": ["ball"] * 6,
            "outcome": ["success", "failure_missed", "collision", "success", "success", "success"],
            "contact_pos": [
                list(good_p),
                [],
                None,
                list(good_p[:2]),
                [np.array([np.nan, 0, 0])] * 4,
                list(good_p),
            ],
            "contact_normal": [
                list(good_n),
                [],
                None,
                list(good_n[:2]),
                list(good_n),
                [np.zeros(3)] * 4,
            ],
        }
    )
    out = quality_table(df, {"ball": ORIGIN}, mu=0.5)
    assert list(out.index) == list(df.index)
    assert list(out["outcome"]) == list(df["outcome"])
    assert (
        out.loc[0, "force_closure"] and out.loc[0, "epsilon"] > 0 and out.loc[0, "reason"] is None
    )
    assert out.loc[1, "reason"] == "no contacts" and out.loc[1, "epsilon"] == 0.0
    assert "not recorded" in out.loc[2, "reason"] and math.isnan(out.loc[2, "epsilon"])
    assert "degenerate" in out.loc[3, "reason"] and out.loc[3, "n_contacts"] == 2
    assert "NaN" in out.loc[4, "reason"]
    assert "zero" in out.loc[5, "reason"]
    single = analytic_quality(good_p, good_n, ORIGIN, mu=0.5)
    assert_allclose(out.loc[0, "epsilon"], single.epsilon)


def test_quality_table_matches_the_per_grasp_function_on_database_arrays():
    # grasplens.database.read returns list columns as object arrays of arrays.
    rng = np.random.default_rng(3)
    rows = []
    for i in range(5):
        p, n = sphere_grasp(rng.normal(size=(3 + i % 3, 3)), radius=0.04)
        rows.append({"contact_pos": np.array(list(p), dtype=object), "contact_normal": list(n)})
    df = pd.DataFrame(rows)
    out = quality_table(df, ORIGIN, radius=0.05)
    for i, row in df.iterrows():
        q = analytic_quality(
            np.stack(row.contact_pos), np.stack(row.contact_normal), ORIGIN, radius=0.05
        )
        assert_allclose(out.loc[i, "epsilon"], q.epsilon)
        assert_allclose(out.loc[i, "sigma_min"], q.sigma_min)


def test_quality_table_empty_frame():
    df = pd.DataFrame({"contact_pos": [], "contact_normal": []})
    out = quality_table(df, ORIGIN)
    assert len(out) == 0 and "epsilon" in out.columns


def test_quality_table_needs_contact_columns():
    with pytest.raises(QualityError, match="lacks column"):
        quality_table(pd.DataFrame({"outcome": ["success"]}), ORIGIN)


def test_quality_table_unknown_object_com_is_a_row_reason():
    p, n = sphere_grasp(TETRAHEDRON)
    df = pd.DataFrame({"object": ["mug"], "contact_pos": [list(p)], "contact_normal": [list(n)]})
    out = quality_table(df, {"ball": ORIGIN})
    assert "no centre of mass for object 'mug'" in out.loc[0, "reason"]


@pytest.mark.parametrize(
    ("points", "normals", "com", "match"),
    [
        (np.zeros((2, 2)), np.zeros((2, 2)), ORIGIN, "expected \\(m, 3\\)"),
        (np.zeros((2, 3)), np.ones((3, 3)), ORIGIN, "like the points"),
        (np.zeros((1, 3)), np.ones((1, 3)), np.zeros(2), "centre of mass"),
        (np.full((1, 3), np.nan), np.ones((1, 3)), ORIGIN, "NaN"),
        (np.zeros((1, 3)), np.zeros((1, 3)), ORIGIN, "are zero"),
    ],
)
def test_invalid_contacts_are_refused(points, normals, com, match):
    with pytest.raises(QualityError, match=match):
        analytic_quality(points, normals, com)


@pytest.mark.parametrize(("kwargs", "match"), [({"mu": -0.1}, "mu="), ({"n_edges": 0}, "n_edges")])
def test_invalid_cone_is_refused(kwargs, match):
    p, n = sphere_grasp(TETRAHEDRON)
    with pytest.raises(QualityError, match=match):
        analytic_quality(p, n, ORIGIN, **kwargs)


def test_invalid_radius_is_refused():
    p, n = sphere_grasp(TETRAHEDRON)
    with pytest.raises(QualityError, match="torque radius"):
        analytic_quality(p, n, ORIGIN, radius=0.0)
