"""Movement primitives: the periodic DMP of learn-to-wipe (Sec. IV-A, eqs. 15-19) and its demonstration.

Pure numpy; no PyBullet here.  One concept per module:

* `canonical`: the canonical system (phi, r), eq. (17);
* `parameters`: `DMPParameters`, the constants of eqs. (17)-(19);
* `basis`: layout of the basis functions of eq. (19) and the hand-over gate;
* `forcing`: the forcing term, eq. (19);
* `transformation`: the transformation system, eq. (18): exact discretisation, inverse;
* `learned`: `LearnedDMP`, the learned record (JSON-able);
* `fitting`: learning the weights by LWR from a trajectory or a demonstration;
* `integrator`: `DMPIntegrator`, the online integrator the controller steps;
* `demonstration`: the demonstration record, its synthesis and the shipped file;
* `segmentation`: transient / periodic split of a demonstration, stored for the shipped one.

Typical use::

    demo = load_demonstration()
    learned = learn_from_demonstration(demo)                          # x, y
    learned = fit_dimension(learned, t_s, z_w, anchor_m=z_approach)  # + z, later
    integrator = DMPIntegrator(learned)
    position_m, velocity_m_s = integrator.step(1 / 60, amplitude)
"""

from bootstrap.primitives.basis import (
    BasisLayout,
    basis_activations,
    basis_layout,
    transient_progress,
)
from bootstrap.primitives.canonical import (
    CanonicalSystem,
    canonical_step,
    canonical_trajectory,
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
    "learn_from_demonstration",
    "learn_periodic_dmp",
    "load_demonstration",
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
