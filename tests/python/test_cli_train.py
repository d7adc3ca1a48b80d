"""`voxmocap train` and `voxmocap evaluate` on a small simulated dataset: the options reach
the model (position tests, mirroring, leaf size), and the report is written; the joint
corrections refitted on a held-out dataset."""

import json

import pytest

pytest.importorskip("anny")

from voxmocap import _core  # noqa: E402
from voxmocap.cli import main  # noqa: E402
from voxmocap.io.model_file import load_forest  # noqa: E402
from voxmocap.studio.simulate import SimulateConfig, simulate  # noqa: E402


@pytest.mark.slow
def test_train_then_evaluate_from_the_command_line(tmp_path, capsys):
    data = tmp_path / "data"
    simulate(SimulateConfig(sequences=2, frames=4, frame_stride=3, random_pose_share=0.5, background_frames=2,
                            seed=9, workers=1), data)
    model_path = tmp_path / "m.vxf"
    assert main(["train", str(data), "--out", str(model_path), "--trees", "2", "--depth", "10", "--candidates", "20",
                 "--subsample", "0.02", "--min-samples-leaf", "10", "--mirror", "--quiet"]) == 0
    model = load_forest(model_path)
    assert model.uses_position  # --position-share defaults to 0.1
    config = model.config
    assert (config.position_share, config.min_samples_leaf, config.subsample_fraction) == (0.1, 10, 0.02)
    assert model.provenance["mirrored"] is True
    assert model.provenance["mean_shift"]["target_radius_m"] == 0.15
    assert model.provenance["limb_pairs"]["wrist_reach_m"] == _core.LimbRepairConfig().wrist_reach_m
    # The command recorded is the one given to main(), not the interpreter's (pytest's) argv.
    assert model.provenance["command"].startswith(f"voxmocap train {data} --out {model_path}")
    capsys.readouterr()
    assert main(["evaluate", str(model_path), str(data), "--report", str(tmp_path / "report"), "--quiet"]) == 0
    results = json.loads((tmp_path / "report" / "results.json").read_text())
    assert results["fused"]["overall"]["frames"] > 0
    assert results["context"]["limb pairs repaired"] is True
    # The repair of collapsed knees and feet can be switched off, to measure it.
    assert main(["--quiet", "evaluate", str(model_path), str(data), "--report", str(tmp_path / "raw"),
                 "--no-limb-pairs"]) == 0
    raw = json.loads((tmp_path / "raw" / "results.json").read_text())
    assert raw["context"]["limb pairs repaired"] is False
    assert raw["fused"]["overall"]["frames"] == results["fused"]["overall"]["frames"]
    # A --forest-config that sets the share keeps it: here the paper's feature alone.
    config_path = tmp_path / "forest.json"
    config_path.write_text(json.dumps({"num_trees": 1, "max_depth": 6, "num_candidates": 10,
                                       "subsample_fraction": 0.02, "position_share": 0.0}))
    assert main(["train", str(data), "--out", str(model_path), "--forest-config", str(config_path), "--quiet"]) == 0
    assert not load_forest(model_path).uses_position
    assert load_forest(model_path).config.position_share == 0.0
    # A missing dataset is a clear error, not a traceback.
    assert main(["train", str(tmp_path / "nowhere"), "--out", str(model_path), "--quiet"]) != 0


@pytest.mark.slow
def test_joint_corrections_fitted_on_held_out_frames_fit_them_better(tmp_path, capsys):
    import numpy as np

    from voxmocap.io.dataset import Dataset
    from voxmocap.tracking.joint_corrections import (INLIER_M, apply_joint_offsets, limb_repair_of_model,
                                                     mean_shift_of_model, modes_of_frames)
    from voxmocap.training.train import label_frames

    def sim(path, seed):
        simulate(SimulateConfig(sequences=3, frames=10, frame_stride=3, random_pose_share=0.5, background_frames=2,
                                seed=seed, workers=1), path)
        return path

    data, held = sim(tmp_path / "data", 9), sim(tmp_path / "held", 10)
    small = ["--trees", "2", "--depth", "10", "--candidates", "20", "--subsample", "0.02", "--quiet"]
    on_training, on_held = tmp_path / "training.vxf", tmp_path / "held.vxf"
    assert main(["train", str(data), "--out", str(on_training), *small]) == 0
    assert main(["train", str(data), "--out", str(on_held), "--offsets-on", str(held), *small]) == 0
    assert "joint corrections fitted on 30 held-out frames" in capsys.readouterr().out
    a, b = load_forest(on_training), load_forest(on_held)
    assert a.provenance["joint_offsets"] != b.provenance["joint_offsets"]
    assert "--offsets-on" in b.provenance["joint_offsets_fitted_on"]
    # Refitting the first model afterwards gives the second's corrections (the same forest).
    refit = tmp_path / "refit.vxf"
    assert main(["--quiet", "fit-offsets", str(on_training), str(held), "--out", str(refit)]) == 0
    assert load_forest(refit).provenance["joint_offsets"] == b.provenance["joint_offsets"]
    # On the held-out frames, the corrections fitted there leave the modes nearer the joints
    # (squared error of the modes within the fit's inlier distance, over all joints).
    frames = label_frames(Dataset(held), progress=False)
    modes, truths = modes_of_frames(b, frames, mean_shift_of_model(b), max_frames=400, limb_repair=limb_repair_of_model(b))
    inlier = np.linalg.norm(truths - modes, axis=2) <= INLIER_M

    def squared(model):
        moved = np.array([apply_joint_offsets(m, model.provenance["joint_offsets"]) for m in modes])
        return float((np.sum((moved - truths) ** 2, axis=2)[inlier]).mean())

    assert squared(b) < squared(a)
    # Held-out frames that are the training frames are refused before training starts.
    assert main(["train", str(data), "--out", str(tmp_path / "x.vxf"), "--offsets-on", str(data), *small]) == 2
    assert "also a training dataset" in capsys.readouterr().err
    assert not (tmp_path / "x.vxf").exists()
