# popengine.learn: the main job from Python, with the CLI's promises about its results folder.
import numpy as np
import pytest

import popengine

# A small main job: the paper's GA settings at a small N and MI, 3 runs of each controller, a short QL.
FLAGS = dict(backend="cpu", population=32, mi=6, seed=3, runs=3, ql_iterations=2, ql_steps=5)


def test_learn_writes_the_results_folder(tmp_path):
    out = tmp_path / "results"
    summary = popengine.learn(out=out, **FLAGS)
    assert summary["backend"] == "cpu"
    for name in summary["files"]:
        assert (out / name).is_file(), name
    assert (out / ".popengine-results").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]   # no temporaries left beside it
    # Its GA half is popengine ga with the same flags, its runs the trials, and the main job's chaining (learned)
    # and AC (0); learn's errors before the loop closure are ga's.
    ga = popengine.ga(**{k: v for k, v in FLAGS.items() if k not in ("runs", "ql_iterations", "ql_steps")}, trials=3,
                      chaining="learned", ac=0)
    assert summary["ga"]["chaining"] == "learned"
    np.testing.assert_array_equal(np.float32(summary["ga"]["final_errors_before_closure"]), ga["motion_error"])
    best = summary["ga"]["best_run"]
    assert best == int(np.argmin(summary["ga"]["final_errors"]))
    assert np.float32(summary["ga"]["best_run_cost"]) == ga["cost"][best]
    np.testing.assert_array_equal(np.float32(summary["ga"]["best_run_motion_error_curve"]), ga["motion_error_curve"][best])
    assert summary["ql"]["iterations"] == 2 and summary["ql"]["runs"] == 3
    # An earlier results folder is replaced whole.
    again = popengine.learn(out=str(out), **dict(FLAGS, seed=4))
    assert again["ga"]["final_errors"] != summary["ga"]["final_errors"]


def test_learn_never_replaces_a_folder_of_the_users(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    with pytest.raises(ValueError, match="--out .*mine holds files popengine did not write"):
        popengine.learn(out=mine, **FLAGS)
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


def test_learn_names_a_bad_flag(tmp_path):
    with pytest.raises(ValueError, match="--ql-steps must be in"):
        popengine.learn(out=tmp_path / "results", **dict(FLAGS, ql_steps=0))
    assert not (tmp_path / "results").exists()


# Issue 27: the docstring listed ql_characters, which learn refuses (runs sets the QL characters).
def test_the_docstring_lists_only_keywords_learn_takes(tmp_path):
    assert "ql_characters" not in popengine.learn.__doc__
    assert "runs" in popengine.learn.__doc__
    with pytest.raises(ValueError, match="unknown flag --ql-characters"):
        popengine.learn(out=tmp_path / "results", ql_characters=3, **FLAGS)
    with pytest.raises(ValueError, match="out holds a NUL character"):
        popengine.learn(out="results\x00elsewhere", **FLAGS)
    assert not (tmp_path / "results").exists()
