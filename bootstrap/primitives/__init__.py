"""Movement primitives: the periodic DMP of learn-to-wipe (Sec. IV-A) and its demonstration.

Pure numpy; no PyBullet here.  Typical use::

    demo = load_demonstration()
    segmentation = segmentation_of(demo)        # stored for the shipped data
    learned = learn_from_demonstration(demo, segmentation)          # x, y
    learned = fit_dimension(learned, t_s, z_w, anchor_m=z_approach)  # + z, later
    integrator = DMPIntegrator(learned)
    position_m, velocity_m_s = integrator.step(1 / 120, amplitude)
"""

from bootstrap.primitives.basis import (
    BasisLayout,
    basis_activations,
    basis_layout,
    handover_gate,
    transient_progress,
)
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
    generate_demonstration,
    load_demonstration,
    save_demonstration,
    shipped_data_path,
    shipped_demonstration_path,
)
from bootstrap.primitives.fitting import (
    fit_dimension,
    fit_dmp,
    fit_weights,
    learn_from_demonstration,
    learn_periodic_dmp,
)
from bootstrap.primitives.forcing import forcing_term
from bootstrap.primitives.integrator import DMPIntegrator
from bootstrap.primitives.learned import LearnedDMP
from bootstrap.primitives.parameters import DMPParameters
from bootstrap.primitives.segmentation import Segmentation, segment_demonstration, segmentation_key, segmentation_of
from bootstrap.primitives.transformation import target_forcing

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
    "segmentation_key",
    "segmentation_of",
    "shipped_data_path",
    "shipped_demonstration_path",
    "target_forcing",
    "transient_progress",
]
