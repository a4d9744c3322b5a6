"""Model build bookkeeping without the network: pinned members, checksums, manifest and idempotence."""

from __future__ import annotations

import hashlib
import io
import json
import tarfile
from pathlib import Path

import numpy as np
import pytest

from lookout.errors import ModelBuildError, ModelError
from lookout.settings import load_settings
from lookout.vision.build import build_models, model_file

CFG = b"[net]\nchannels=3\n[convolutional]\nfilters=2\nsize=1\nstride=1\npad=1\nactivation=linear\n"
WEIGHTS = np.array([0, 2, 0], "<i4").tobytes() + np.zeros(1, "<i8").tobytes() + np.ones(8, "<f4").tobytes()
NAMES = b"person\n"


def _setup(tmp_path: Path, weights_sha: str | None = None) -> Path:
    """A models folder with a sources.toml, and the package archive already in the download cache."""
    models = tmp_path / "models"
    models.mkdir()
    folder = tmp_path / "cache" / "downloads" / "fakepkg-1.0"
    folder.mkdir(parents=True)
    with tarfile.open(folder / "fakepkg-1.0.tar.gz", "w:gz") as tar:
        for name, data in (("cfg", CFG), ("weights", WEIGHTS), ("names", NAMES)):
            info = tarfile.TarInfo(f"fakepkg-1.0/{name}")
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
    sha = {"cfg": CFG, "weights": WEIGHTS, "names": NAMES}
    lines = [
        "[[model]]",
        'name = "tiny"',
        'output = "tiny.onnx"',
        'converter = "darknet"',
        'package = "fakepkg"',
        'version = "1.0"',
        'archive = "sdist"',
        'licence = "MIT"',
        "[model.members]",
    ]
    for role, data in sha.items():
        digest = weights_sha if (role == "weights" and weights_sha) else hashlib.sha256(data).hexdigest()
        lines.append(f'{role} = {{ path = "fakepkg-1.0/{role}", sha256 = "{digest}" }}')
    (models / "sources.toml").write_text("\n".join(lines) + "\n")
    return tmp_path


def test_build_writes_model_and_manifest_then_skips(tmp_path: Path) -> None:
    root = _setup(tmp_path)
    settings = load_settings(models=root / "models", cache=root / "cache")
    assert build_models(settings) == {"tiny": "built"}
    manifest = json.loads((root / "models" / "manifest.json").read_text())["models"]["tiny"]
    out = root / "models" / "tiny.onnx"
    assert manifest["sha256"] == hashlib.sha256(out.read_bytes()).hexdigest()
    assert manifest["source"]["members"]["weights"]["sha256"] == hashlib.sha256(WEIGHTS).hexdigest()
    assert manifest["licence"] == "MIT"
    assert manifest["source"]["version"] == "1.0"
    assert model_file(settings, "tiny") == out
    assert build_models(settings) == {"tiny": "up to date"}
    assert build_models(settings, force=True) == {"tiny": "built"}


def test_tampered_output_is_rebuilt_and_refused_until_then(tmp_path: Path) -> None:
    root = _setup(tmp_path)
    settings = load_settings(models=root / "models", cache=root / "cache")
    build_models(settings)
    (root / "models" / "tiny.onnx").write_bytes(b"garbage")
    with pytest.raises(ModelError, match="manifest"):
        model_file(settings, "tiny")
    assert build_models(settings) == {"tiny": "built"}


def test_checksum_mismatch_is_a_build_error(tmp_path: Path) -> None:
    root = _setup(tmp_path, weights_sha="0" * 64)
    settings = load_settings(models=root / "models", cache=root / "cache")
    with pytest.raises(ModelBuildError, match=r"fakepkg-1.0/weights has sha256 .* expected 0000"):
        build_models(settings)
    assert not (root / "models" / "tiny.onnx").exists()


def test_unbuilt_model_says_how_to_build(tmp_path: Path) -> None:
    settings = load_settings(models=tmp_path)
    with pytest.raises(ModelError, match="lookout models build"):
        model_file(settings, "yolov3-tiny")


def test_pip_failure_is_a_build_error(tmp_path: Path) -> None:
    root = _setup(tmp_path)
    for archive in (root / "cache" / "downloads" / "fakepkg-1.0").iterdir():
        archive.unlink()
    text = (root / "models" / "sources.toml").read_text().replace('version = "1.0"', 'version = "1.0 ; ="')
    (root / "models" / "sources.toml").write_text(text)
    settings = load_settings(models=root / "models", cache=root / "cache")
    with pytest.raises(ModelBuildError, match="pip download fakepkg"):
        build_models(settings)
