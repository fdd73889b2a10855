"""handwheel.export_opensim writes the files `handwheel export-opensim` writes, byte for byte."""

from pathlib import Path

import pytest

import handwheel


@pytest.mark.parametrize("params,flags", [({"duration_s": 1.0}, ["--duration", "1"]),
                                          ({"arm": "anatomical", "duration_s": 0.5},
                                           ["--arm", "anatomical", "--duration", "0.5"])])
def test_the_export_equals_the_command_lines(cli, tmp_path, params, flags):
    cli("export-opensim", *flags, "--out", tmp_path / "cli")
    r = handwheel.export_opensim(tmp_path / "py", **params)
    assert len(r) == round(params["duration_s"] / 0.01)
    ours = sorted(p.relative_to(tmp_path / "py") for p in (tmp_path / "py").rglob("*") if p.is_file())
    theirs = sorted(p.relative_to(tmp_path / "cli") for p in (tmp_path / "cli").rglob("*") if p.is_file())
    assert ours == theirs and any(p.suffix == ".osim" for p in ours)
    for rel in ours:
        assert (tmp_path / "py" / rel).read_bytes() == (tmp_path / "cli" / rel).read_bytes(), rel


def test_an_unwritable_folder_is_an_os_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(OSError):
        handwheel.export_opensim(Path(blocker) / "sub", duration_s=0.1)
