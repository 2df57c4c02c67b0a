"""The learned room's pure parts: the MTRNN against eqs. (1)-(3) by hand, masks, scaling, weights, the wipe rule."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from bootstrap.errors import BadInput, ControlError  # noqa: E402
from bootstrap.learned.keys import INPUT_SETS  # noqa: E402
from bootstrap.learned.mtrnn import CF, CS, IO, MTRNN, connectivity, generation_alpha, io_mask  # noqa: E402
from bootstrap.learned.normalise import Ranges, joint_ranges, tactile_ranges  # noqa: E402
from bootstrap.learned.training import (  # noqa: E402
    CheckpointSelection, fit_mtrnn, load_weights, pick_restarts, save_weights, train_cae, train_cae_drawn, train_mtrnn,
)
from bootstrap.learned.wipe_rule import side_coverage, side_success  # noqa: E402
from bootstrap.targets import load_targets  # noqa: E402


def _model(masks) -> MTRNN:
    return MTRNN(np.asarray(masks), torch.Generator().manual_seed(3))


def test_one_step_equals_eqs_1_to_3_by_hand():
    """Two steps of the MTRNN equal eq. (1), (2) and the feedback of eq. (3) computed with numpy."""
    model = _model([io_mask(INPUT_SETS["image_tactile_joint"])])
    with torch.no_grad():
        model.bias.normal_(0, 0.1, generator=torch.Generator().manual_seed(4))
    rng = np.random.default_rng(0)
    data = rng.uniform(-0.9, 0.9, (1, 2, 3, IO)).astype(np.float32)
    out, slow = model.teacher_forced(torch.from_numpy(data), alpha=0.9)
    w = (model.weight * model.connections)[0].detach().numpy().astype(float)
    b = model.bias[0, 0].detach().numpy().astype(float)
    tau = np.r_[np.full(IO, 2.0), np.full(CF, 5.0), np.full(CS, 50.0)]
    u = np.zeros((2, IO + CF + CS))
    y = np.tanh(u)
    x_io = data[0, :, 0].astype(float)
    for t in range(2):
        x = np.concatenate((x_io, y[:, IO:]), axis=1)
        u = (1 - 1 / tau) * u + (1 / tau) * (x @ w.T + b)
        y = np.tanh(u)
        np.testing.assert_allclose(out[0, :, t].detach().numpy(), y[:, :IO], atol=1e-5)
        np.testing.assert_allclose(slow[0, :, t].detach().numpy(), y[:, IO + CF:], atol=1e-5)
        x_io = 0.9 * y[:, :IO] + 0.1 * data[0, :, t + 1]


def test_the_settled_initial_state_is_steps_with_the_first_input_held():
    """initial_state(x0, k) equals k steps from zero with x0 as input, and teacher_forced starts from it."""
    model = _model([io_mask(INPUT_SETS["image_tactile_joint"])])
    rng = np.random.default_rng(5)
    data = torch.from_numpy(rng.uniform(-0.9, 0.9, (1, 2, 4, IO)).astype(np.float32))
    with torch.no_grad():
        state = model.zero_state(2)
        for _ in range(3):
            _, state = model.step(data[:, :, 0], state)
        settled = model.initial_state(data[:, :, 0], 3)
        torch.testing.assert_close(settled[0], state[0])
        first, _ = model.step(data[:, :, 0], state)
        out, _ = model.teacher_forced(data, settle_steps=3)
        torch.testing.assert_close(out[:, :, 0], first)
        assert torch.equal(model.initial_state(data[:, :, 0], 0)[0], model.zero_state(2)[0])


def test_connections_are_the_classic_mtrnns():
    """IO talks only to Cf; Cs only to Cf and itself."""
    mask = connectivity().numpy()
    io, cf, cs = slice(0, IO), slice(IO, IO + CF), slice(IO + CF, IO + CF + CS)
    assert mask[io, io].sum() == 0 and mask[io, cs].sum() == 0 and mask[cs, io].sum() == 0
    assert mask[io, cf].all() and mask[cf, cf].all() and mask[cs, cs].all() and mask[cf, cs].all()


def test_generation_alpha_is_table_ii():
    """1.0 for the 7 joints, 0.2 for the 12 taxels and 15 image features."""
    alpha = generation_alpha()
    assert np.all(alpha[:7] == 1.0) and np.all(alpha[7:] == 0.2)


def test_a_missing_modality_has_no_effect_and_no_gradient():
    """A model without image nodes gives the same outputs whatever the image data, and its image weights get no gradient."""
    model = _model([io_mask(INPUT_SETS["tactile_joint"])])
    rng = np.random.default_rng(1)
    data = torch.from_numpy(rng.uniform(-0.9, 0.9, (1, 2, 5, IO)).astype(np.float32))
    other = data.clone()
    other[..., 19:] = torch.from_numpy(rng.uniform(-0.9, 0.9, (1, 2, 5, 15)).astype(np.float32))
    out_a, _ = model.teacher_forced(data)
    out_b, _ = model.teacher_forced(other)
    torch.testing.assert_close(out_a[..., :19], out_b[..., :19])
    model.loss(data).sum().backward()
    assert float(model.weight.grad[0, :, 19:IO].abs().max()) == 0.0


def test_models_side_by_side_equal_models_alone():
    """Training three input sets in one batched computation gives each the weights it gets when trained alone."""
    rng = np.random.default_rng(2)
    data = rng.uniform(-0.9, 0.9, (3, 6, IO))
    masks = np.array([io_mask(m) for m in INPUT_SETS.values()])
    together = MTRNN(masks, torch.Generator().manual_seed(5))
    alone = together.subset([1])
    fit_mtrnn(together, data, 3)
    fit_mtrnn(alone, data, 3)
    torch.testing.assert_close(together.weight[1:2], alone.weight, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(together.bias[1:2], alone.bias, rtol=1e-5, atol=1e-6)


def test_step_weights_leave_outputs_out_of_the_loss():
    """A zero step weight drops that output from eq. (4): changing the data it predicts changes nothing; unit weights give the plain mean."""
    model = _model([io_mask(INPUT_SETS["image_tactile_joint"])])
    rng = np.random.default_rng(11)
    data = torch.from_numpy(rng.uniform(-0.9, 0.9, (1, 2, 6, IO)).astype(np.float32))
    weights = torch.ones(2, 5)
    torch.testing.assert_close(model.loss(data, step_weights=weights), model.loss(data))
    weights[1, :3] = 0.0  # sequence 1: outputs 0-2 (predicting steps 1-3) left out
    changed = data.clone()
    changed[0, 1, 3] += 0.5  # step 3 of sequence 1 is predicted by output 2 only; the input feeds back at 0.1
    alpha = torch.full((IO,), 1.0)  # with alpha 1 the data after step 0 never enters the inputs
    torch.testing.assert_close(model.loss(changed, alpha=alpha, step_weights=weights), model.loss(data, alpha=alpha, step_weights=weights))
    assert not torch.allclose(model.loss(changed, alpha=alpha), model.loss(data, alpha=alpha))
    with pytest.raises(ValueError, match=r"step_weights \(5,\): must be \(sequences, steps - 1\) = \(2, 5\)"):
        model.loss(data, step_weights=torch.ones(5))  # one row for every sequence would scale the loss, not weight it


def test_a_per_node_feedback_rate_feeds_each_modality_its_own_share():
    """alpha per IO node: 1 for a node keeps its data out of the next input, 0 feeds the data alone."""
    model = _model([io_mask(INPUT_SETS["image_tactile_joint"])])
    rng = np.random.default_rng(12)
    data = torch.from_numpy(rng.uniform(-0.9, 0.9, (1, 1, 4, IO)).astype(np.float32))
    alpha = torch.ones(IO)
    alpha[7:19] = 0.0  # tactile from the data, everything else from the model's own output
    other = data.clone()
    other[..., 1:, :7] += 0.3  # joints after step 0: never seen with alpha 1
    torch.testing.assert_close(model.teacher_forced(other, alpha=alpha)[0], model.teacher_forced(data, alpha=alpha)[0])
    other = data.clone()
    other[..., 1:, 7:19] += 0.3  # taxels after step 0: seen in full
    assert not torch.allclose(model.teacher_forced(other, alpha=alpha)[0][..., 1:, :], model.teacher_forced(data, alpha=alpha)[0][..., 1:, :])


def test_fit_with_unit_step_weights_and_the_paper_rate_per_node_fits_as_without():
    """fit_mtrnn's alpha per node (all 0.9) and unit step weights train as its defaults do."""
    data = np.random.default_rng(13).uniform(-0.9, 0.9, (3, 6, IO))
    masks = np.array([io_mask(INPUT_SETS["image_tactile_joint"])])
    plain, options = MTRNN(masks, torch.Generator().manual_seed(14)), MTRNN(masks, torch.Generator().manual_seed(14))
    fit_mtrnn(plain, data, 3)
    fit_mtrnn(options, data, 3, alpha=np.full(IO, 0.9), step_weights=np.ones((3, 5)))
    torch.testing.assert_close(options.weight, plain.weight, rtol=1e-5, atol=1e-6)


def test_checkpoint_selection_keeps_each_models_best_checkpoint():
    """Each model gets back the weights of its best-scoring checkpoint (the later one on a tie); other iterations are not scored."""
    rng = np.random.default_rng(4)
    data = rng.uniform(-0.9, 0.9, (3, 6, IO))
    masks = np.array([io_mask(m) for m in INPUT_SETS.values()])
    scores = iter([np.array([0.5, 0.2, 0.1]), np.array([0.4, 0.2, 0.3]), np.array([0.1, 0.1, 0.2])])
    snapshots = {}

    def score(model):
        snapshots[len(snapshots)] = model.weight.detach().clone()
        return next(scores)

    selection = CheckpointSelection(2, score)
    model = MTRNN(masks, torch.Generator().manual_seed(6))
    fit_mtrnn(model, data, 6, on_iteration=selection)
    assert selection.iterations == [2, 4, 6]
    selection.restore_best(model)
    for m, checkpoint in enumerate([0, 1, 1]):
        torch.testing.assert_close(model.weight[m], snapshots[checkpoint][m])
    assert selection.summary(["a", "b", "c"])["selected_iteration"] == {"a": 2, "b": 4, "c": 4}


def test_restart_zero_draws_the_weights_of_a_run_without_restarts():
    """Tiling the input sets' masks for restarts keeps the first restart's initial weights those of the untiled batch."""
    masks = np.array([io_mask(m) for m in INPUT_SETS.values()])
    alone = MTRNN(masks, torch.Generator().manual_seed(9))
    tiled = MTRNN(np.tile(masks, (3, 1)), torch.Generator().manual_seed(9))
    assert torch.equal(tiled.weight[:3], alone.weight)
    assert not torch.equal(tiled.weight[3:6], alone.weight)
    picked = tiled.subset([4, 0])
    assert torch.equal(picked.weight, tiled.weight[[4, 0]]) and torch.equal(picked.io_mask, tiled.io_mask[[4, 0]])


def test_pick_restarts_keeps_each_sets_best_validation_then_lowest_loss():
    """Per input set the restart with the best validation score is kept, the lower final loss breaking a tie or standing in without validation."""
    # two input sets, three restarts: model r * 2 + s
    scores = np.array([0.5, 0.7, 0.9, 0.7, 0.9, 0.6])
    losses = np.array([1.0, 2.0, 3.0, 1.5, 0.5, 1.0])
    assert pick_restarts(scores, losses, 2) == [4, 3]
    assert pick_restarts(np.full(6, np.nan), losses, 2) == [4, 5]


def test_the_learning_rate_decays_to_its_final_share():
    """With final_lr_share < 1 the cosine schedule ends the training at that share of the start rate."""
    data = np.random.default_rng(7).uniform(-0.9, 0.9, (2, 5, IO))
    model = MTRNN(np.array([io_mask(INPUT_SETS["image_joint"])]), torch.Generator().manual_seed(8))
    seen = []
    original = torch.optim.Adam.step

    def spy(self, *args, **kwargs):
        seen.append(self.param_groups[0]["lr"])
        return original(self, *args, **kwargs)

    torch.optim.Adam.step = spy
    try:
        fit_mtrnn(model, data, 4, final_lr_share=0.1)
    finally:
        torch.optim.Adam.step = original
    assert seen[0] == pytest.approx(1e-3) and seen[-1] == pytest.approx(1e-3 * (0.1 + 0.9 * 0.5 * (1 + np.cos(np.pi * 3 / 4))))


def test_training_is_deterministic():
    """The same seed gives the same MTRNN weights, bit for bit."""
    rng = np.random.default_rng(3)
    data = rng.uniform(-0.9, 0.9, (4, 8, IO))
    masks = np.array([io_mask(INPUT_SETS["image_joint"])])
    a, _ = train_mtrnn(data, masks, 5, np.random.SeedSequence(9))
    b, _ = train_mtrnn(data, masks, 5, np.random.SeedSequence(9))
    assert torch.equal(a.weight, b.weight)


def test_weights_round_trip_and_a_changed_file_is_refused(tmp_path):
    """Saved weights load back equal; a file whose sha256 differs from the log's is refused with BadInput."""
    model = _model([io_mask(INPUT_SETS["image_joint"])])
    path = tmp_path / "m.npz"
    sha = save_weights(path, model)
    other = load_weights(path, sha, _model([io_mask(INPUT_SETS["image_joint"])]))
    assert torch.equal(other.weight, model.weight)
    path.write_bytes(path.read_bytes()[:-1] + b"x")
    with pytest.raises(BadInput, match="sha256 differs"):
        load_weights(path, sha, model)


def test_scaling_round_trip_and_ranges():
    """Scaled data lie in [-0.9, 0.9] and unscale back; the taxels share one range from 0."""
    rng = np.random.default_rng(4)
    joints = rng.normal(0, 0.5, (10, 7))
    ranges = joint_ranges(joints)
    scaled = ranges.scale(joints)
    assert scaled.min() >= -0.9 and scaled.max() <= 0.9
    np.testing.assert_allclose(ranges.unscale(scaled), joints)
    tactile = tactile_ranges(np.abs(rng.normal(0, 1, (10, 12))))
    assert np.all(tactile.low == 0) and np.all(tactile.high == tactile.high[0])
    assert Ranges.from_dict(ranges.to_dict()).to_dict() == ranges.to_dict()


def _sweep(spec, side: str, share: float, force: float):
    """Pad poses pressing on ``side`` of the profile over the first ``share`` of its length."""
    path = spec.profile_path
    on = np.flatnonzero(path.side == ["left", "upper", "right"].index(side))
    chosen = on[: max(1, int(len(on) * share))]
    tcp = path.points_m[chosen] - 0.003 * path.normals[chosen]
    return np.full(len(chosen), force), tcp, path.normals[chosen]


def test_wipe_rule_on_a_known_sweep():
    """Pressing along 80 % of the big cube's top wipes it (the pad's width adds its half at the end); 0.05 N wipes nothing."""
    spec = load_targets()["big_cube"]
    force, tcp, normal = _sweep(spec, "upper", 0.8, 2.0)
    coverage = side_coverage(spec.profile_path, force, tcp, normal)
    upper = spec.upper_width_mm / 1000
    assert coverage["upper"] == pytest.approx(min(1.0, 0.8 + 0.03 / upper), abs=0.02)
    assert coverage["left"] < 0.3 and coverage["right"] == 0.0
    assert side_success(coverage) == {"left": False, "upper": True, "right": False}
    weak = side_coverage(spec.profile_path, force * 0 + 0.05, tcp, normal)
    assert weak == {"left": 0.0, "upper": 0.0, "right": 0.0}


def test_wipe_rule_half_a_side_fails():
    """Wiping half of a dome's left side is not more than 2/3 of it."""
    spec = load_targets()["big_bowl"]
    force, tcp, normal = _sweep(spec, "left", 0.45, 1.0)
    coverage = side_coverage(spec.profile_path, force, tcp, normal)
    assert 0.4 < coverage["left"] < 2 / 3
    assert side_success(coverage)["left"] is False


def test_a_cae_stuck_at_the_mean_image_is_drawn_again_then_refused():
    """A CAE not below the stuck share of the mean image's error is drawn again; after the last draw the stage fails."""
    frames = np.random.default_rng(5).integers(0, 256, (8, 96, 128, 3), dtype=np.uint8)
    seed = np.random.SeedSequence(1)
    model, losses, quality = train_cae_drawn(frames, 2, seed, stuck_share=10.0)
    assert quality["draws"] == 1 and len(losses) == 2 and quality["reconstruction_error"] < 10 * quality["mean_image_error"]
    alone, alone_losses = train_cae(frames, 2, np.random.SeedSequence(1))
    np.testing.assert_array_equal(losses, alone_losses)  # a first draw that learns is train_cae's own
    seen = []
    with pytest.raises(ControlError, match="stayed at the mean image in 2 draws"):
        train_cae_drawn(frames, 1, np.random.SeedSequence(1), lambda **f: seen.append(f), draws=2, stuck_share=0.0)
    assert len(seen) == 2


def _policy_inputs(rng: np.random.Generator, steps: int):
    from bootstrap.learned.normalise import feature_ranges
    from bootstrap.learned.policy import Scalers

    joints = rng.uniform(-0.5, 0.5, (steps, 7))
    tactile = rng.uniform(0.0, 2.0, (steps, 12))
    images = rng.integers(0, 256, (steps, 96, 128, 3), dtype=np.uint8)
    scalers = Scalers(joint_ranges(joints), tactile_ranges(tactile), feature_ranges(rng.uniform(-1, 1, (20, 15))))
    return joints, tactile, images, scalers


def test_an_ensemble_of_copies_commands_what_one_model_does_and_of_two_the_mean_input():
    """An ensemble of one model twice commands what the model alone does (to float32's rounding: the batched
    product may sum in another order); of two models, each gets eq. (3) on their mean output."""
    from bootstrap.learned.cae import CAE
    from bootstrap.learned.policy import MTRNNPolicy

    torch.manual_seed(0)
    cae = CAE().eval()
    joints, tactile, images, scalers = _policy_inputs(np.random.default_rng(4), 4)
    full = io_mask(INPUT_SETS["image_tactile_joint"])
    pair = MTRNN(np.array([full, full]), torch.Generator().manual_seed(9)).eval()
    one = pair.subset([0])
    twice = pair.subset([0, 0])
    alone, copies, both = MTRNNPolicy(cae, one, scalers, 2), MTRNNPolicy(cae, twice, scalers, 2, ensemble=True), MTRNNPolicy(cae, pair, scalers, 2, ensemble=True)
    for t in range(4):
        a = alone(t, joints[t], tactile[t], images[t])
        np.testing.assert_allclose(copies(t, joints[t], tactile[t], images[t]), a, rtol=1e-6, atol=1e-8)
        both(t, joints[t], tactile[t], images[t])
    records = both.records()
    members = [MTRNNPolicy(cae, pair.subset([m]), scalers, 2) for m in range(2)]
    for m, member in enumerate(members):   # each member stepped on the ensemble's inputs by hand
        with torch.no_grad():
            x0 = torch.from_numpy(records["inputs"][0].astype(np.float32)).view(1, 1, IO)
            state = member.model.initial_state(x0, 2)
            outs = []
            for t in range(4):
                y, state = member.model.step(torch.from_numpy(records["inputs"][t].astype(np.float32)).view(1, 1, IO), state)
                outs.append(y.view(IO).numpy())
        members[m] = np.array(outs)
    np.testing.assert_allclose(records["outputs"], (members[0] + members[1]) / 2, rtol=1e-6, atol=1e-7)
    with pytest.raises(ValueError, match="one model"):
        MTRNNPolicy(cae, pair, scalers)
    mixed = MTRNN(np.array([full, io_mask(INPUT_SETS["image_joint"])]), torch.Generator().manual_seed(9))
    with pytest.raises(ValueError, match="share one input set"):
        MTRNNPolicy(cae, mixed, scalers, ensemble=True)
