"""`voxmocap fit-offsets` (training/held_out_offsets.py): the joint corrections refitted on
held-out folders, the rest of the model kept, and the model's own training folders refused."""

from stand_in_dataset import write_any_model, write_stand_in_dataset
from voxmocap.cli import main
from voxmocap.io.model_file import load_forest
from voxmocap.tracking.confidence_calibration import PROVENANCE_KEY as CONFIDENCE_KEY
from voxmocap.tracking.joint_corrections import PROVENANCE_KEY
from voxmocap.training.held_out_offsets import FITTED_ON_KEY


def test_fit_offsets_refits_the_corrections_keeps_the_rest_and_refuses_training_folders(tmp_path, rig3, capsys):
    ds_path = write_stand_in_dataset(tmp_path / "ds", rig3, frames=4)
    model_path = write_any_model(tmp_path / "model.vxf")
    out = tmp_path / "fitted.vxf"
    assert main(["--quiet", "fit-offsets", str(model_path), str(ds_path), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "joint corrections fitted on 4 held-out frames" in printed and "calibrate-confidence" not in printed
    before, after = load_forest(model_path).provenance, load_forest(out).provenance
    assert "fit-offsets" in after[FITTED_ON_KEY] and str(ds_path) in after[FITTED_ON_KEY]
    assert isinstance(after[PROVENANCE_KEY], dict)
    assert {k: v for k, v in after.items() if k not in (PROVENANCE_KEY, FITTED_ON_KEY)} == before

    # A model with a confidence calibration is told that it is now stale.
    assert main(["calibrate-confidence", str(out), str(ds_path)]) == 0
    capsys.readouterr()
    assert main(["--quiet", "fit-offsets", str(out), str(ds_path)]) == 0
    assert "run voxmocap calibrate-confidence on it again" in capsys.readouterr().out
    assert CONFIDENCE_KEY in load_forest(out).provenance

    # The model's training folder is refused by name, and the file is left as it was.
    trained = tmp_path / "trained.vxf"
    model = load_forest(model_path)
    model.update_provenance({"datasets": [{"dataset": str(ds_path.resolve()), "sequences": []}]})
    model.save(trained)
    kept = trained.read_bytes()
    assert main(["--quiet", "fit-offsets", str(trained), str(ds_path)]) == 2
    assert "the model was trained on this dataset" in capsys.readouterr().err
    assert trained.read_bytes() == kept


def test_a_model_without_the_canonical_heading_is_refused(tmp_path, rig3, capsys):
    ds_path = write_stand_in_dataset(tmp_path / "ds", rig3, frames=2)
    model_path = write_any_model(tmp_path / "model.vxf")
    model = load_forest(model_path)
    model.update_provenance({"canonical_heading": False})
    model.save(model_path)
    assert main(["--quiet", "fit-offsets", str(model_path), str(ds_path)]) == 2
    assert "canonical heading" in capsys.readouterr().err
