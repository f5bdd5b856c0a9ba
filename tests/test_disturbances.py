import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from propgc_env.disturbances import (
    LoadSchedule,
    LoadStep,
    Push,
    PushSchedule,
    paper_hip_load_schedule,
    sample_load_schedule,
    sample_pushes,
)


def test_mass_is_zero_before_the_first_step_and_piecewise_constant_after():
    schedule = LoadSchedule([LoadStep(1.0, 2.0), LoadStep(3.0, 5.0), LoadStep(4.0, 0.0)], (7,))
    times = [0.0, 0.999, 1.0, 2.9, 3.0, 3.5, 4.0, 100.0]
    assert [schedule.mass_at(t) for t in times] == [0.0, 0.0, 2.0, 2.0, 5.0, 5.0, 0.0, 0.0]


def test_force_world_splits_the_weight_equally_over_bodies():
    schedule = LoadSchedule([LoadStep(0.0, 10.0)], bodies=(3, 8))
    F = schedule.force_world(1.0)
    assert F.shape == (2, 3)
    np.testing.assert_allclose(F, [[0.0, 0.0, -49.05], [0.0, 0.0, -49.05]])
    total = schedule.force_world(1.0, gravity=(0.0, 0.0, -1.0)).sum(axis=0)
    np.testing.assert_allclose(total, [0.0, 0.0, -10.0])
    np.testing.assert_array_equal(schedule.force_world(-1.0), np.zeros((2, 3)))


@pytest.mark.parametrize(
    ("steps", "bodies", "match"),
    [
        ([LoadStep(2.0, 1.0), LoadStep(1.0, 1.0)], (1,), "sorted"),
        ([LoadStep(1.0, 1.0), LoadStep(1.0, 2.0)], (1,), "sorted"),
        ([LoadStep(0.0, 1.0)], (), "bodies"),
        ([LoadStep(0.0, 1.0)], (2, 2), "bodies"),
    ],
)
def test_load_schedule_rejects_unsorted_steps_and_bad_bodies(steps, bodies, match):
    with pytest.raises(ValueError, match=match):
        LoadSchedule(steps, bodies)


@pytest.mark.parametrize(("t", "mass", "match"), [(0.0, -1.0, "mass"), (np.nan, 1.0, "t_start")])
def test_load_step_rejects_negative_mass_and_nan_time(t, mass, match):
    with pytest.raises(ValueError, match=match):
        LoadStep(t, mass)


def test_paper_hip_schedule_hangs_bar_plus_bag_masses_for_hold_seconds_each():
    schedule = paper_hip_load_schedule(bodies=(4, 9), hold=10.0)
    mid_phase = [5.0 + 10.0 * i for i in range(8)]
    expected = [0.0, 1.3, 3.8, 6.3, 8.8, 11.3, 0.0, 0.0]
    np.testing.assert_allclose([schedule.mass_at(t) for t in mid_phase], expected)
    np.testing.assert_allclose(schedule.force_world(55.0)[:, 2], -11.3 * 9.81 / 2)
    assert schedule.bodies == (4, 9)


def test_paper_hip_schedule_can_read_levels_as_totals():
    schedule = paper_hip_load_schedule(bodies=(1,), hold=2.0, levels_include_bar=True)
    masses = [schedule.mass_at(1.0 + 2.0 * i) for i in range(7)]
    np.testing.assert_allclose(masses, [0.0, 1.3, 2.5, 5.0, 7.5, 10.0, 0.0])


def test_push_schedule_sums_active_pushes_per_body():
    schedule = PushSchedule(
        [
            Push(1.0, 0.5, [10.0, 0.0, 0.0], body=5),
            Push(1.2, 0.5, [0.0, 20.0, 0.0], body=5),
            Push(3.0, 0.1, [0.0, 0.0, 30.0], body=2),
        ]
    )
    assert schedule.bodies == (2, 5)
    np.testing.assert_array_equal(schedule.force_at(0.9), np.zeros((2, 3)))
    np.testing.assert_array_equal(schedule.force_at(1.0), [[0, 0, 0], [10, 0, 0]])
    np.testing.assert_array_equal(schedule.force_at(1.3), [[0, 0, 0], [10, 20, 0]])
    np.testing.assert_array_equal(schedule.force_at(1.5), [[0, 0, 0], [0, 20, 0]])  # end excluded
    np.testing.assert_array_equal(schedule.force_at(3.05), [[0, 0, 30], [0, 0, 0]])


def test_empty_push_schedule_gives_no_rows():
    assert PushSchedule().force_at(0.0).shape == (0, 3)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"duration": 0.0}, "duration"),
        ({"force": [1.0, 0.0]}, "force"),
        ({"force": [np.nan, 0.0, 0.0]}, "force"),
        ({"body": -1}, "body"),
    ],
)
def test_push_rejects_bad_parameters(kwargs, match):
    params = {"t_start": 0.0, "duration": 0.1, "force": [1.0, 0.0, 0.0], "body": 1} | kwargs
    with pytest.raises(ValueError, match=match):
        Push(**params)


@given(st.integers(0, 2**32 - 1), st.integers(0, 10))
def test_sampled_load_schedule_is_sorted_within_bounds(seed, n_steps):
    schedule = sample_load_schedule(
        np.random.default_rng(seed), bodies=(1, 2), max_mass=5.0, n_steps=n_steps,
        t_range=(1.0, 9.0),
    )
    times = [s.t_start for s in schedule.steps]
    assert len(times) == n_steps and times == sorted(times)
    assert all(1.0 <= t <= 9.0 for t in times)
    assert all(0.0 <= s.mass <= 5.0 for s in schedule.steps)


def test_sampled_masses_are_uniform_up_to_max_mass():
    schedule = sample_load_schedule(np.random.default_rng(0), (1,), 8.0, 4000, (0.0, 1e3))
    masses = np.array([s.mass for s in schedule.steps])
    np.testing.assert_allclose(masses.mean(), 4.0, atol=0.15)
    assert masses.max() > 7.9


def test_sampled_pushes_are_horizontal_with_magnitude_and_duration_in_range():
    schedule = sample_pushes(
        np.random.default_rng(0), body=3, n=200, force_range=(50.0, 100.0),
        duration_range=(0.1, 0.2), t_range=(0.0, 20.0),
    )
    forces = np.array([p.force for p in schedule.pushes])
    norms = np.linalg.norm(forces, axis=1)
    assert schedule.bodies == (3,)
    np.testing.assert_array_equal(forces[:, 2], 0.0)
    assert np.all((norms >= 50.0) & (norms <= 100.0))
    assert all(0.1 <= p.duration <= 0.2 and 0.0 <= p.t_start <= 20.0 for p in schedule.pushes)
    # Directions cover the circle: the mean unit vector is near zero.
    np.testing.assert_allclose((forces / norms[:, None]).mean(axis=0), 0.0, atol=0.15)


def test_sampling_is_reproducible_from_the_seed():
    a = sample_pushes(np.random.default_rng(5), 1, 5, (1.0, 2.0), (0.1, 0.2), (0.0, 5.0))
    b = sample_pushes(np.random.default_rng(5), 1, 5, (1.0, 2.0), (0.1, 0.2), (0.0, 5.0))
    for t in np.linspace(0.0, 5.0, 101):
        np.testing.assert_array_equal(a.force_at(t), b.force_at(t))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"force_range": (-1.0, 2.0)}, "force_range"),
        ({"duration_range": (0.0, 0.2)}, "duration_range"),
        ({"t_range": (5.0, 1.0)}, "t_range"),
        ({"n": -1}, "n"),
    ],
)
def test_sample_pushes_rejects_bad_ranges(kwargs, match):
    params = {
        "body": 1, "n": 2, "force_range": (1.0, 2.0), "duration_range": (0.1, 0.2),
        "t_range": (0.0, 5.0),
    } | kwargs
    with pytest.raises(ValueError, match=match):
        sample_pushes(np.random.default_rng(0), **params)


def test_sample_load_schedule_rejects_negative_max_mass():
    with pytest.raises(ValueError, match="max_mass"):
        sample_load_schedule(np.random.default_rng(0), (1,), -1.0, 2, (0.0, 1.0))


def test_default_push_azimuths_are_the_full_circle_draw_as_before():
    """The ``azimuth_range`` default draws exactly what the fixed U(0, 2 pi) draw gave, so every
    seeded episode of an existing scenario is unchanged."""
    rng = np.random.default_rng(7)
    schedule = sample_pushes(np.random.default_rng(7), body=3, n=5, force_range=(10.0, 20.0),
                             duration_range=(0.1, 0.2), t_range=(0.0, 5.0))
    rng.uniform(0.0, 5.0, size=5), rng.uniform(0.1, 0.2, size=5)
    magnitudes = rng.uniform(10.0, 20.0, size=5)
    azimuths = rng.uniform(0.0, 2.0 * np.pi, size=5)          # the draw before the range existed
    forces = np.array([p.force for p in schedule.pushes])     # in draw order (only the starts are sorted)
    np.testing.assert_array_equal(forces[:, 0], magnitudes * np.cos(azimuths))
    np.testing.assert_array_equal(forces[:, 1], magnitudes * np.sin(azimuths))


@pytest.mark.parametrize("azimuth", [0.0, np.pi / 2, -np.pi / 4, np.pi])
def test_a_fixed_azimuth_pushes_along_that_direction(azimuth):
    schedule = sample_pushes(np.random.default_rng(0), body=3, n=3, force_range=(50.0, 50.0),
                             duration_range=(0.1, 0.1), t_range=(1.0, 2.0), azimuth_range=(azimuth, azimuth))
    for p in schedule.pushes:
        np.testing.assert_allclose(p.force, [50.0 * np.cos(azimuth), 50.0 * np.sin(azimuth), 0.0], atol=1e-12)


def test_a_reversed_or_infinite_azimuth_range_is_an_error_naming_it():
    for bad in [(1.0, 0.0), (0.0, np.inf)]:
        with pytest.raises(ValueError, match="azimuth_range"):
            sample_pushes(np.random.default_rng(0), 3, 1, (1.0, 2.0), (0.1, 0.2), (0.0, 1.0), azimuth_range=bad)
