"""Output paths are checked before any work starts: a folder given where a file is meant, or a place
that cannot be written, is one line and exit 2 before the view is built or a network trained."""

import pytest

from brain_topokit.cli.main import main


def _refused(capsys, argv, expected):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0], err


@pytest.mark.parametrize("flag", ["--html", "--screenshot"])
def test_view_refuses_a_folder_as_its_output_file(flag, capsys, tmp_path):
    _refused(capsys, ["view", "--preset", "net46", "--no-meshes", flag, str(tmp_path)], f"{flag} {tmp_path} is a folder")


def test_view_refuses_a_place_that_cannot_be_a_folder(capsys, tmp_path):
    (tmp_path / "a_file").write_text("x")
    _refused(capsys, ["view", "--preset", "net46", "--no-meshes", "--html", str(tmp_path / "a_file" / "v.html")],
             "--html's folder")


@pytest.mark.parametrize("flag", ["--out", "--plot"])
def test_score_refuses_a_folder_as_its_output_before_training(flag, capsys, tmp_path):
    _refused(capsys, ["score", "linear", "--steps", "1000", "--cache", str(tmp_path / "cache"), flag, str(tmp_path)],
             f"{flag} {tmp_path} is a folder")
    assert not list((tmp_path / "cache").glob("*.json"))


@pytest.mark.parametrize("summary, expected", [
    ("rank,n_nodes\n1,3\n", "has no 'name' column"), ("", "cannot be read as a table"),
    ("name\ncand99\n", "lists 'cand99'"),
], ids=["no name column", "empty", "a listed candidate missing"])
def test_a_wrong_candidates_folder_is_refused_naming_its_summary(summary, expected, capsys, tmp_path):
    folder = tmp_path / "cands"
    folder.mkdir()
    (folder / "summary.csv").write_text(summary)
    _refused(capsys, ["score", str(folder), "--steps", "1000", "--cache", str(tmp_path / "c")], expected)
