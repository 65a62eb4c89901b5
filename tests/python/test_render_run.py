"""Rendering (against `klimt render`'s PNG) and scene runs."""
import pathlib

import numpy as np
import pytest

from conftest import SEVEN_DOF, SOURCE_DIR, UR5, cli, q_text
from png import read_png


def test_render_equals_the_command_line(klimt, tmp_path):
    model = klimt.load_model(str(UR5))
    q = [0.3, -1.2, 1.4, -1.7, -1.57, 0.2]
    image = klimt.render(model, q, width=160, height=120)
    assert image.shape == (120, 160, 3) and image.dtype == np.uint8
    assert image.std() > 5 and len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # not blank
    out = tmp_path / "ur5.png"
    cli("render", UR5, f"--q={q_text(q)}", "--size", "160x120", "-o", out, json_output=False)
    expected = read_png(out)[:, :, :3]
    assert expected.shape == image.shape
    assert np.abs(expected.astype(int) - image.astype(int)).max() <= 2


def test_renderer_draws_many_pictures(klimt):
    model = klimt.load_model(str(SEVEN_DOF))
    renderer = klimt.Renderer(96, 64, samples=1)
    first = renderer.render(model, model.q_initial)
    moved = renderer.render(model, model.q_initial + 0.5, camera={"azimuth": 35, "elevation": 22})
    again = renderer.render(model, model.q_initial)
    assert first.shape == (64, 96, 3)
    np.testing.assert_array_equal(first, again)
    assert np.abs(first.astype(int) - moved.astype(int)).max() > 50
    view = renderer.render(model, None, camera={"position": [2, -2, 1.5], "target": [0.5, 0, 0.6], "fov": 50})
    assert view.std() > 5
    with pytest.raises(ValueError, match="unknown key 'zoom'"):
        renderer.render(model, None, camera={"zoom": 2})
    with pytest.raises(ValueError, match=r"render: q has shape \(2,\)"):
        renderer.render(model, [0, 0])


def test_run_scene_returns_the_report(klimt, tmp_path):
    report = klimt.run_scene(SOURCE_DIR / "scenes" / "step_response.yaml", tmp_path / "out", video=False, gif=False,
                             plots=False, frames=False, width=64, height=48)
    assert pathlib.Path(report["output_dir"]).resolve() == (tmp_path / "out").resolve()
    assert "report.json" in report["files"]
    assert (tmp_path / "out" / "report.json").exists()
    assert report["duration"] > 0 and isinstance(report["joints"], (list, dict))
    with pytest.raises(klimt.Error, match="missing.yaml"):
        klimt.run_scene(tmp_path / "missing.yaml", tmp_path / "x")
