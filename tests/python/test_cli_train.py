"""`voxmocap train` and `voxmocap evaluate` on a small simulated dataset: the options reach
the model (position tests, mirroring, leaf size), and the report is written."""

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
