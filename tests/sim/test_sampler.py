"""Grasp hypotheses (seed 001 eq. 2): reproducible per (seed, id), on the surface, area-weighted."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy import stats

from grasplens.geometry.se3 import quat_to_matrix
from grasplens.objects import load_object
from grasplens.sim.sampler import (
    Hypotheses,
    SurfaceSampler,
    hypothesis_rng,
    hypothesis_uniforms,
)

HALF_EXTENTS = np.array([0.025, 0.075, 0.10])  # the built-in box, 0.05 x 0.15 x 0.20 m
N_LARGE = 20000


@pytest.fixture(scope="module")
def box_mesh():
    mesh = load_object("box").mesh
    assert_allclose(mesh.bounds, [-HALF_EXTENTS, HALF_EXTENTS], atol=1e-9)
    return mesh


@pytest.fixture(scope="module")
def many(box_mesh) -> Hypotheses:
    return SurfaceSampler().sample(box_mesh, 7, np.arange(N_LARGE))


def assert_same_hypotheses(a: Hypotheses, b: Hypotheses) -> None:
    assert_allclose(a.ids, b.ids, atol=0)
    for field in ("pos", "quat", "surface", "offset"):
        assert_allclose(getattr(a, field), getattr(b, field), atol=0, err_msg=field)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    ids=st.lists(st.integers(0, 10**6), min_size=1, max_size=20, unique=True),
    order=st.randoms(use_true_random=False),
)
def test_a_hypothesis_depends_only_on_seed_and_id(box_mesh, seed, ids, order):
    sampler = SurfaceSampler()
    batch = sampler.sample(box_mesh, seed, np.array(ids))
    shuffled = list(ids)
    order.shuffle(shuffled)
    reordered = sampler.sample(box_mesh, seed, np.array(shuffled))
    position = {hid: k for k, hid in enumerate(shuffled)}
    perm = np.array([position[hid] for hid in ids])
    for field in ("pos", "quat", "surface", "offset"):
        assert_allclose(getattr(reordered, field)[perm], getattr(batch, field), atol=0)
    alone = sampler.sample(box_mesh, seed, np.array([ids[-1]]))
    assert_allclose(alone.pos[0], batch.pos[-1], atol=0)
    assert_allclose(alone.quat[0], batch.quat[-1], atol=0)


def test_batch_and_single_samples_agree(box_mesh):
    sampler = SurfaceSampler()
    batch = sampler.sample(box_mesh, 0, np.arange(50))
    singles = [sampler.sample(box_mesh, 0, np.array([i])) for i in range(50)]
    assert len(batch) == 50
    assert_allclose(np.concatenate([s.pos for s in singles]), batch.pos, atol=0)
    assert_allclose(np.concatenate([s.quat for s in singles]), batch.quat, atol=0)
    # A scalar id is accepted as a batch of one.
    assert_same_hypotheses(sampler.sample(box_mesh, 0, np.int64(3)), singles[3])


def test_a_different_seed_gives_different_poses(box_mesh):
    sampler = SurfaceSampler()
    a = sampler.sample(box_mesh, 0, np.arange(100))
    b = sampler.sample(box_mesh, 1, np.arange(100))
    assert np.all(np.linalg.norm(a.pos - b.pos, axis=1) > 0)
    assert np.all(np.abs(a.quat - b.quat).max(axis=1) > 0)
    # Different ids under one seed differ too: ids are not a shared stream offset.
    assert np.unique(a.pos, axis=0).shape[0] == 100


def test_surface_points_lie_on_the_box_surface(many):
    on_face = np.isclose(np.abs(many.surface), HALF_EXTENTS, rtol=0, atol=1e-9)
    assert np.all(on_face.sum(axis=1) >= 1)
    assert np.all(np.abs(many.surface) <= HALF_EXTENTS + 1e-9)


def test_surface_points_are_area_weighted(many):
    on_face = np.isclose(np.abs(many.surface), HALF_EXTENTS, rtol=0, atol=1e-9)
    areas = np.array([0.15 * 0.20, 0.05 * 0.20, 0.05 * 0.15])  # faces normal to x, y, z
    fraction = on_face.sum(axis=0) / len(many)
    assert_allclose(fraction, areas / areas.sum(), atol=0.015)
    # Opposite faces of a pair are equally likely.
    x_faces = many.surface[on_face[:, 0]]
    assert_allclose(np.mean(x_faces[:, 0] > 0), 0.5, atol=0.02)


def test_surface_points_are_uniform_within_a_face(many):
    # On the faces x = ±0.025 the (y, z) coordinates must be uniform over the face, not
    # bunched at the triangles' corners or along the diagonal that splits the face.
    on_x = np.isclose(np.abs(many.surface[:, 0]), HALF_EXTENTS[0], rtol=0, atol=1e-9)
    y, z = many.surface[on_x, 1], many.surface[on_x, 2]
    assert stats.kstest(y, stats.uniform(-0.075, 0.15).cdf).statistic < 0.03
    assert stats.kstest(z, stats.uniform(-0.10, 0.20).cdf).statistic < 0.03
    counts, _, _ = np.histogram2d(y, z, bins=4, range=[[-0.075, 0.075], [-0.10, 0.10]])
    assert_allclose(counts / counts.sum(), np.full((4, 4), 1 / 16), atol=0.01)


def test_offsets_are_uniform_within_range(many):
    assert np.all(many.offset >= -0.04)
    assert np.all(many.offset <= 0.04)
    assert stats.kstest(many.offset, stats.uniform(-0.04, 0.08).cdf).statistic < 0.02


def test_offset_range_is_configurable(box_mesh):
    hyp = SurfaceSampler(offset_range=(0.01, 0.02)).sample(box_mesh, 0, np.arange(500))
    assert np.all((hyp.offset >= 0.01) & (hyp.offset <= 0.02))
    assert hyp.offset.max() - hyp.offset.min() > 0.009


def test_tcp_is_offset_from_the_surface_along_the_approach_axis(many):
    approach = quat_to_matrix(many.quat)[:, :, 2]
    assert_allclose(many.pos, many.surface - approach * many.offset[:, None], atol=1e-12)
    assert_allclose(
        np.linalg.norm(many.pos - many.surface, axis=1), np.abs(many.offset), atol=1e-12
    )


def test_orientations_are_unit_canonical_and_unbiased(many):
    assert_allclose(np.linalg.norm(many.quat, axis=1), 1.0, atol=1e-12)
    assert np.all(many.quat[:, 0] >= 0.0)
    # Approach directions cover the sphere evenly: mean of unit vectors ≈ 0.
    approach = quat_to_matrix(many.quat)[:, :, 2]
    assert_allclose(approach.mean(axis=0), np.zeros(3), atol=0.03)


def test_shapes_and_dtypes(many):
    assert many.ids.dtype == np.int64
    assert many.pos.shape == (N_LARGE, 3)
    assert many.quat.shape == (N_LARGE, 4)
    assert many.surface.shape == (N_LARGE, 3)
    assert many.offset.shape == (N_LARGE,)


@pytest.mark.parametrize("bad", [-1, 2**64])
def test_an_id_outside_the_counter_range_is_refused(bad):
    with pytest.raises(ValueError, match=rf"hypothesis id {bad} outside 0 \.\. 2\*\*64 - 1"):
        hypothesis_uniforms(0, [3, bad, 7], 4)


@pytest.mark.parametrize("seed", [0, 7, 2**64 + 3])
@pytest.mark.parametrize("stream", [0, 1])
def test_batch_uniforms_equal_numpy_own_generator_bit_for_bit(seed, stream):
    ids = [0, 5, 2**63 + 1, 2**64 - 1, 12, 12]
    for n in (1, 3, 4, 5, 8, 9):  # one block of four words, and across block boundaries
        batch = hypothesis_uniforms(seed, ids, n, stream)
        assert batch.shape == (len(ids), n)
        for row, hid in zip(batch, ids, strict=True):
            assert np.array_equal(row, hypothesis_rng(seed, hid, stream).random(n))
    assert hypothesis_uniforms(seed, [], 6).shape == (0, 6)
