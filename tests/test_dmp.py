"""Property and oracle tests of the periodic DMP (learn-to-wipe Sec. IV-A) and its demonstration.

Pattern amplitude, used to normalise errors: half the peak-to-peak extent of the
periodic part of the demonstration along its largest dimension (x, ~6 cm).  RMSE is
the root mean square of the Euclidean position error over the samples compared.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import bootstrap.primitives.segmentation as segmentation_module
from bootstrap.primitives import (
    DEMONSTRATION_SEED,
    CanonicalSystem,
    DMPIntegrator,
    Demonstration,
    DMPParameters,
    LearnedDMP,
    Segmentation,
    basis_activations,
    basis_layout,
    canonical_step,
    canonical_trajectory,
    fit_dimension,
    forcing_term,
    generate_demonstration,
    learn_from_demonstration,
    load_demonstration,
    segment_demonstration,
    segmentation_key,
    segmentation_of,
    shipped_data_path,
)

DT = 0.01  # demonstration sample step (s)


@pytest.fixture(scope="module")
def demo():
    return load_demonstration()


@pytest.fixture(scope="module")
def segmentation(demo):
    return segment_demonstration(demo.t_s, demo.xy_m)


@pytest.fixture(scope="module")
def learned(demo, segmentation):
    return learn_from_demonstration(demo, segmentation)


@pytest.fixture(scope="module")
def amplitude_m(demo, segmentation):
    periodic = demo.xy_m[segmentation.transient_end_index :]
    return float(np.max(np.ptp(periodic, axis=0)) / 2.0)


def simulate(learned, duration_s, dt, amplitude=1.0, position0_m=None, velocity0_m_s=None):
    """Times (T,), positions and velocities (T, D) of `DMPIntegrator.step` every dt from a reset, t = 0 included."""
    integrator = DMPIntegrator(learned, position0_m, velocity0_m_s)
    n = int(math.floor(duration_s / dt + 1e-9))
    position, velocity = [integrator.position_m], [integrator.velocity_m_s]
    for _ in range(n):
        p, v = integrator.step(dt, amplitude)
        position.append(p)
        velocity.append(v)
    return dt * np.arange(n + 1), np.array(position), np.array(velocity)


def _rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


def _aligned_rmse(reference: np.ndarray, candidate: np.ndarray, max_shift: int) -> float:
    """Smallest RMSE over integer sample shifts of ``candidate`` against ``reference``."""
    n = reference.shape[0]
    best = math.inf
    for k in range(-max_shift, max_shift + 1):
        lo, hi = max(0, -k), min(n, n - k)
        best = min(best, _rmse(reference[lo:hi], candidate[lo + k : hi + k]))
    return best


# ----------------------------------------------------------------------------- canonical system


@pytest.mark.parametrize("radius0", [0.05, 0.5, 1.6, 3.0])
def test_canonical_radius_converges_monotonically(radius0):
    """The radius of eq. (17b) moves monotonically to mu from below and above, and the phase grows at Omega."""
    system = CanonicalSystem(omega=2.0 * math.pi / 2.0, mu=1.0, eta=2.0, alpha=1.0, beta=1.0)
    t = np.arange(0.0, 20.0, 0.01)
    phase, radius = canonical_trajectory(t, system, radius0=radius0, phase0=0.3)
    steps = np.diff(radius)
    assert np.all(steps >= 0) if radius0 < 1.0 else np.all(steps <= 0)
    assert np.all(np.abs(radius - 1.0) <= abs(radius0 - 1.0))
    assert abs(radius[-1] - 1.0) < 1e-9
    np.testing.assert_allclose(phase, 0.3 + system.omega * t, rtol=0, atol=1e-12)
    new_phase, _ = canonical_step(0.3, radius0, 0.25, system)
    assert new_phase == pytest.approx(0.3 + 0.25 * system.omega, abs=1e-15)


def test_canonical_large_step_does_not_overshoot():
    """One big step of a stiff radius lands on the limit-cycle side it started from."""
    system = CanonicalSystem(omega=1.0, mu=1.0, eta=50.0, alpha=2.0, beta=0.5)
    for radius0 in (0.3, 2.0):
        _, radius = canonical_step(0.0, radius0, 1.0, system)
        assert (radius <= 1.0) if radius0 < 1.0 else (radius >= 1.0)
        assert abs(radius - 1.0) < 1e-6


def test_from_timing_ends_handover_at_transient_s():
    """from_timing picks eta so the hand-over gate closes exactly at transient_s."""
    params = DMPParameters.from_timing(2.0, 1.4)
    assert params.transient_s == pytest.approx(1.4, rel=1e-9)
    _, radius = canonical_trajectory(np.array([1.4]), params.canonical, params.initial_radius)
    assert radius[0] == pytest.approx(params.handover_radius, rel=1e-6)


# ----------------------------------------------------------------------------- eqs. (18), (19)


def test_forcing_term_equals_hand_computed_eq19(learned):
    """forcing_term matches a direct evaluation of eq. (19) with the documented basis functions."""
    params = learned.parameters
    layout = basis_layout(params)
    radius = params.mu + params.handover_residual**0.8 * (params.initial_radius - params.mu)  # xi = 0.8
    phase = 1.234
    rho = abs(radius - params.mu) / abs(params.initial_radius - params.mu)
    xi = math.log(rho) / math.log(params.handover_residual)
    u = min(max((xi - params.handover_onset) / (1.0 - params.handover_onset), 0.0), 1.0)
    gate = u**3 * (6 * u * u - 15 * u + 10)
    psi = [(1 - gate) * math.exp(-h * (xi - c) ** 2) for c, h in zip(layout.transient_centres, layout.transient_widths)]
    varphi = [gate * math.exp(layout.periodic_width * (math.cos(phase - c) - 1)) for c in layout.periodic_centres]
    expected = [
        (np.dot(psi, learned.transient_weights[d]) + np.dot(varphi, learned.periodic_weights[d]))
        / (sum(psi) + sum(varphi))
        for d in range(learned.n_dims)
    ]
    got = forcing_term([phase], [radius], layout, learned.transient_weights, learned.periodic_weights)[0]
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert 0.0 < gate < 1.0  # the point really mixes both families


def test_basis_families_hand_over(learned):
    """Transient functions carry the start, the periodic ones alone carry the limit cycle."""
    params = learned.parameters
    layout = basis_layout(params)
    transient, periodic = basis_activations([0.0, 0.0], [params.initial_radius, params.mu], layout)
    assert transient[0].sum() > 0 and periodic[0].sum() == 0
    assert transient[1].sum() == 0 and periodic[1].sum() > 0


@pytest.mark.parametrize("dt", [1.0 / 60.0, 0.05])
def test_step_matches_ode_solver(learned, dt):
    """DMPIntegrator.step follows a fine ODE solution of eqs. (17)-(18) with the same forcing term (19).

    From the default start through the transient and two periods, with the amplitude
    changed between steps (1.0, then 1.4 from the middle on): the step holds a over a
    step, so the reference holds it over the same intervals.  Tolerance 0.05 mm at
    every step against ~6 cm of motion, for the control rate (dt = 1/60 s, two internal
    substeps) and a coarse dt (0.05 s, five substeps); measured 0.016 and 0.022 mm,
    the first-order hold of the forcing term over a substep.
    """
    params = learned.parameters
    layout = basis_layout(params)
    omega, az, bz = params.omega, params.alpha_z, params.beta_z
    g = learned.anchors_m
    system = params.canonical

    def rhs(t, y, amplitude):
        phase, radius = y[0], y[1]
        v, x = y[2:4], y[4:6]
        f = forcing_term([phase], [radius], layout, learned.transient_weights, learned.periodic_weights)[0]
        dr = system.eta * (system.mu**system.alpha - radius**system.alpha) * radius**system.beta
        return np.concatenate([[omega, dr], omega * x, omega * (az * (bz * (g - v) - x) + amplitude * f)])

    n_steps = int(round((params.transient_s + 2.0 * params.period_s) / dt))
    switch = n_steps // 2
    amplitudes = np.where(np.arange(n_steps) < switch, 1.0, 1.4)
    integrator = DMPIntegrator(learned)
    stepped = np.array([integrator.step(dt, a)[0] for a in amplitudes])
    state = np.concatenate([[0.0, params.initial_radius], learned.start_position_m, [0.0, 0.0]])
    reference = []
    for first, last, amplitude in ((0, switch, 1.0), (switch, n_steps, 1.4)):
        t_eval = dt * np.arange(first + 1, last + 1)
        solution = solve_ivp(rhs, (dt * first, dt * last), state, t_eval=t_eval, args=(amplitude,),
                             rtol=1e-10, atol=1e-12, method="DOP853")
        reference.append(solution.y[2:4].T)
        state = solution.y[:, -1]
    error = np.linalg.norm(stepped - np.concatenate(reference), axis=1)
    assert error.max() < 5e-5


# ----------------------------------------------------------------------------- learning from the demonstration


def test_reproduces_periodic_part(demo, segmentation, learned, amplitude_m):
    """The DMP learned from the shipped demonstration reproduces its periodic part within 5 % RMSE."""
    t, position, _ = simulate(learned, float(demo.t_s[-1]), DT)
    periodic = slice(segmentation.transient_end_index, None)
    unaligned = _rmse(demo.xy_m[periodic], position[periodic]) / amplitude_m
    aligned = _aligned_rmse(demo.xy_m[periodic], position[periodic], max_shift=10) / amplitude_m
    assert aligned <= unaligned < 0.05


def test_other_start_reaches_same_limit_cycle(demo, learned, amplitude_m):
    """From 5 cm off at rest the DMP reaches the demonstration's limit cycle within a few periods."""
    duration = 4.0 * learned.parameters.period_s + learned.parameters.transient_s
    _, nominal, _ = simulate(learned, duration, DT)
    _, moved, _ = simulate(learned, duration, DT, position0_m=learned.start_position_m + [0.05, 0.0],
                           velocity0_m_s=[0.0, 0.0])
    _, standstill, _ = simulate(learned, duration, DT, position0_m=[0.05, 0.05])
    late = slice(int(round((duration - 2.0 * learned.parameters.period_s) / DT)), None)
    assert _rmse(nominal[late], moved[late]) / amplitude_m < 0.05
    assert _rmse(nominal[late], standstill[late]) / amplitude_m < 0.05
    assert np.linalg.norm(nominal[0] - moved[0]) == pytest.approx(0.05)  # they did start apart


@pytest.mark.parametrize("amplitude", [0.5, 1.5])
def test_amplitude_scales_offsets_from_anchor(learned, amplitude):
    """Amplitude a scales the periodic pattern's offsets from the anchor g, and its extent, by a."""
    period = learned.parameters.period_s
    duration = learned.parameters.transient_s + 5.0 * period
    window = slice(-int(round(2.0 * period / DT)), None)
    _, nominal, _ = simulate(learned, duration, DT, 1.0)
    _, scaled, _ = simulate(learned, duration, DT, amplitude)
    offsets = nominal[window] - learned.anchors_m
    np.testing.assert_allclose(scaled[window] - learned.anchors_m, amplitude * offsets,
                               atol=0.01 * np.abs(offsets).max())
    ratio = np.ptp(scaled[window], axis=0) / np.ptp(nominal[window], axis=0)
    np.testing.assert_allclose(ratio, amplitude, rtol=0.02)


def test_amplitude_may_change_every_step(learned):
    """A per-call amplitude change is followed within a period: offsets from g become a times the nominal ones."""
    integrator = DMPIntegrator(learned)
    for _ in range(int((learned.parameters.transient_s + learned.parameters.period_s) * 120.0)):
        integrator.step(1.0 / 120.0)
    reference = DMPIntegrator(learned)
    reference.reset(integrator.position_m, integrator.velocity_m_s, integrator.phase, integrator.radius)
    for _ in range(120):
        position, _ = integrator.step(1.0 / 120.0, 1.5)
        nominal, _ = reference.step(1.0 / 120.0, 1.0)
    np.testing.assert_allclose(position - learned.anchors_m, 1.5 * (nominal - learned.anchors_m), atol=1e-4)


# ----------------------------------------------------------------------------- segmentation and data


@pytest.mark.parametrize("seed", [DEMONSTRATION_SEED, 1, 2, 3])
def test_segmentation_finds_period_and_transient_end(seed):
    """Segmentation from the data alone finds the period within 3 % and the transient end within 0.3 s."""
    demo = generate_demonstration(seed)
    found = segment_demonstration(demo.t_s, demo.xy_m)
    assert found.period_s == pytest.approx(demo.true_period_s, rel=0.03)
    assert abs(found.transient_end_s - demo.true_transient_end_s) <= 0.3


def test_shipped_file_is_the_seeded_demonstration(demo):
    """The shipped CSV equals generate_demonstration(DEMONSTRATION_SEED) to its printed precision."""
    generated = generate_demonstration(DEMONSTRATION_SEED)
    np.testing.assert_allclose(demo.t_s, generated.t_s, atol=1e-4)
    np.testing.assert_allclose(demo.xy_m, generated.xy_m, atol=1e-7)
    assert demo.true_period_s is None
    extent = np.ptp(demo.xy_m[demo.t_s > generated.true_transient_end_s], axis=0)
    assert 0.10 < extent[0] < 0.14 and 0.06 < extent[1] < 0.10
    assert 0.10 <= np.linalg.norm(demo.xy_m[0]) <= 0.16


def test_stored_segmentation_is_the_shipped_demonstrations(demo, segmentation):
    """The shipped segmentation record holds the shipped demonstration's key and equals a fresh segmentation.

    Equal to round-off: another numpy or scipy release may reorder a sum (period 1.971465049913 s
    stored, 1.971465049894 s fresh with numpy 2.4.6 and scipy 1.17.1). The run uses the record, so
    its results do not move with the libraries.
    """
    record = json.loads(shipped_data_path(segmentation_module.RECORD_FILE).read_text())
    regenerate = "stale record: run python -m bootstrap.primitives.make_demonstration"
    assert record["key"] == segmentation_key(demo), regenerate
    stored = Segmentation.from_dict(record["segmentation"])
    assert stored.transient_end_index == segmentation.transient_end_index, regenerate
    assert stored.transient_end_s == segmentation.transient_end_s, regenerate
    assert stored.period_s == pytest.approx(segmentation.period_s, rel=1e-9), regenerate
    assert stored.tolerance_m == pytest.approx(segmentation.tolerance_m, rel=1e-9), regenerate


def test_segmentation_of_segments_only_data_without_a_record(demo, monkeypatch):
    """segmentation_of returns the record for the shipped demonstration and segments anything else."""
    calls = []
    monkeypatch.setattr(segmentation_module, "segment_demonstration", lambda t, xy: calls.append(t.size) or "fresh")
    stored = Segmentation.from_dict(json.loads(shipped_data_path(segmentation_module.RECORD_FILE).read_text())["segmentation"])
    assert segmentation_of(demo) == stored and calls == []
    nudged = Demonstration(t_s=demo.t_s, xy_m=demo.xy_m + np.array([1e-12, 0.0]))
    assert segmentation_of(nudged) == "fresh" and calls == [demo.t_s.size]


def test_generation_is_deterministic():
    """Same seed, same demonstration; another seed, another one."""
    a, b, c = generate_demonstration(5), generate_demonstration(5), generate_demonstration(6)
    np.testing.assert_array_equal(a.xy_m, b.xy_m)
    assert not np.array_equal(a.xy_m[:100], c.xy_m[:100])


# ----------------------------------------------------------------------------- records and extra dimensions


def test_json_round_trip_gives_identical_rollouts(learned):
    """A LearnedDMP survives to_dict -> JSON -> from_dict with bit-identical rollouts."""
    restored = LearnedDMP.from_dict(json.loads(json.dumps(learned.to_dict())))
    assert restored.parameters == learned.parameters
    assert restored.dimension_names == learned.dimension_names
    _, a, va = simulate(learned, 6.0, DT, 1.2)
    _, b, vb = simulate(restored, 6.0, DT, 1.2)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(va, vb)


def test_from_dict_rejects_malformed(learned):
    """Malformed records and parameters raise ValueError (TypeError for a wrong type) naming the problem."""
    data = learned.to_dict()
    data["anchors_m"] = [0.0]
    with pytest.raises(ValueError, match="anchors_m"):
        LearnedDMP.from_dict(data)
    with pytest.raises(TypeError, match="expected a dict"):
        LearnedDMP.from_dict([data])
    with pytest.raises(ValueError, match="alpha_z / beta_z"):
        DMPParameters(period_s=2.0, eta=1.0, alpha_z=25.0, beta_z=5.0)
    with pytest.raises(TypeError, match="n_periodic"):
        DMPParameters(period_s=2.0, eta=1.0, n_periodic=40.0)
    with pytest.raises(ValueError, match="period_s"):
        DMPParameters(period_s=-2.0, eta=1.0)


def test_fit_dimension_with_non_mean_anchor(learned):
    """An extra z system fitted with a non-mean anchor reproduces its trace; a scales its offset from the anchor."""
    params = learned.parameters
    approach_height = 0.03
    t_trace = np.arange(int(round(4.0 / DT)), int(round(12.0 / DT))) * DT  # whole periods after the transient
    z_trace = -0.004 + 0.0015 * np.sin(2.0 * params.omega * t_trace + 0.3) + 0.001 * np.cos(params.omega * t_trace)
    extended = fit_dimension(learned, t_trace, z_trace, anchor_m=approach_height, name="z")
    assert extended.dimension_names == ("x", "y", "z")
    assert extended.anchors_m[2] == approach_height
    t, position, _ = simulate(extended, 12.0, DT, 1.0, position0_m=[*learned.start_position_m, approach_height])
    _, planar, _ = simulate(learned, 12.0, DT, 1.0)
    np.testing.assert_allclose(position[:, :2], planar, atol=1e-12)  # x, y untouched
    span = (t >= t_trace[0] - 1e-9) & (t <= t_trace[-1] + 1e-9)
    offset = np.abs(z_trace - approach_height).max()
    z_rmse = float(np.sqrt(np.mean((position[span, 2] - z_trace) ** 2)))
    assert z_rmse < 0.01 * offset
    _, pressed, _ = simulate(extended, 12.0, DT, 1.5, position0_m=[*learned.start_position_m, approach_height])
    np.testing.assert_allclose(pressed[span, 2] - approach_height, 1.5 * (position[span, 2] - approach_height),
                               atol=0.01 * offset)
    assert np.all(pressed[span, 2] < position[span, 2])  # deeper press below the approach height
    replaced = fit_dimension(extended, t_trace, z_trace + 0.001, anchor_m=approach_height, name="z")
    assert replaced.n_dims == 3


def test_fit_dimension_from_logged_canonical_state(learned):
    """A z trace logged with the integrator's own (phase, radius) after a non-default reset is reproduced."""
    params = learned.parameters
    dt = 1.0 / 120.0
    recorder = DMPIntegrator(learned)
    recorder.reset(phase=1.0, radius=params.mu)  # skip the transient, start mid-pattern
    t, phase, radius, z = [], [], [], []
    for k in range(int(4.0 * params.period_s / dt)):
        recorder.step(dt)
        t.append(recorder.time_s)
        phase.append(recorder.phase)
        radius.append(recorder.radius)
        z.append(-0.005 + 0.002 * math.sin(recorder.phase))
    extended = fit_dimension(learned, t, z, anchor_m=0.02, canonical_state=(phase, radius))
    player = DMPIntegrator(extended)
    player.reset([*recorder.learned.start_position_m, z[0]], phase=1.0, radius=params.mu)
    replayed = np.array([player.step(dt)[0][2] for _ in t])
    settled = slice(int(0.5 / dt), None)
    assert np.sqrt(np.mean((replayed[settled] - np.array(z)[settled]) ** 2)) < 0.01 * 0.027


@pytest.mark.parametrize("args, code", [(["--help"], 0), (["-h"], 0), (["--out", "x.csv"], 2), (["a.csv", "b.csv"], 2)])
def test_make_demonstration_reads_no_option_as_a_file_name(tmp_path, monkeypatch, capsys, args, code):
    """`make_demonstration --help` prints its usage and a stray option is refused; neither writes a file."""
    from bootstrap.primitives import make_demonstration

    monkeypatch.chdir(tmp_path)
    assert make_demonstration.main(args) == code
    out, err = capsys.readouterr()
    assert "make_demonstration [output.csv]" in (out if code == 0 else err)
    assert list(tmp_path.iterdir()) == []
