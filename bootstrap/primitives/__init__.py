"""Movement primitives: the periodic DMP of learn-to-wipe (Sec. IV-A) and its demonstration.

Pure numpy; no PyBullet here.  Typical use::

    demo = load_demonstration()
    segmentation = segment_demonstration(demo.t_s, demo.xy_m)
    learned = learn_from_demonstration(demo, segmentation)          # x, y
    learned = fit_dimension(learned, t_s, z_w, anchor_m=z_approach)  # + z, later
    integrator = DMPIntegrator(learned)
    position_m, velocity_m_s = integrator.step(1 / 120, amplitude)
"""

from bootstrap.primitives.canonical import (
    CanonicalSystem,
    canonical_step,
    canonical_trajectory,
    radius_rate,
    radius_travel_time,
)
from bootstrap.primitives.demonstration import (
    DEMONSTRATION_SEED,
    Demonstration,
    Segmentation,
    generate_demonstration,
    learn_from_demonstration,
    load_demonstration,
    save_demonstration,
    segment_demonstration,
    shipped_demonstration_path,
)
from bootstrap.primitives.dmp import (
    BasisLayout,
    DMPIntegrator,
    DMPParameters,
    LearnedDMP,
    basis_activations,
    basis_layout,
    fit_dimension,
    fit_dmp,
    fit_weights,
    forcing_term,
    handover_gate,
    learn_periodic_dmp,
    simulate,
    target_forcing,
    transient_progress,
)

__all__ = [
    "BasisLayout",
    "CanonicalSystem",
    "DEMONSTRATION_SEED",
    "DMPIntegrator",
    "DMPParameters",
    "Demonstration",
    "LearnedDMP",
    "Segmentation",
    "basis_activations",
    "basis_layout",
    "canonical_step",
    "canonical_trajectory",
    "fit_dimension",
    "fit_dmp",
    "fit_weights",
    "forcing_term",
    "generate_demonstration",
    "handover_gate",
    "learn_from_demonstration",
    "learn_periodic_dmp",
    "load_demonstration",
    "radius_rate",
    "radius_travel_time",
    "save_demonstration",
    "segment_demonstration",
    "shipped_demonstration_path",
    "simulate",
    "target_forcing",
    "transient_progress",
]
