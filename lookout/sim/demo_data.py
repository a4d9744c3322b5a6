"""The demo footage: OpenCV's vtest.avi, taken from Debian's opencv-doc package into the cache."""

from __future__ import annotations

import shutil
import subprocess
import tarfile
import tempfile
from pathlib import Path

from lookout.errors import DataError

PACKAGE = "opencv-doc"
MEMBER = "usr/share/doc/opencv-doc/examples/data/vtest.avi"
FILE_NAME = "vtest.avi"


def demo_video(cache: Path) -> Path:
    """The cached vtest.avi, downloading opencv-doc with `apt-get download` and extracting it if missing."""
    target = cache / "demo" / FILE_NAME
    if target.is_file() and target.stat().st_size > 0:
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        work = Path(tmp)
        _run(["apt-get", "download", PACKAGE], work)
        debs = sorted(work.glob(f"{PACKAGE}_*.deb"))
        if not debs:
            raise DataError(f"apt-get download {PACKAGE} produced no .deb in {work}")
        extracted = _extract_member(debs[0], work)
        partial = target.with_suffix(".part")
        shutil.move(str(extracted), partial)
        partial.replace(target)
    return target


def _extract_member(deb: Path, work: Path) -> Path:
    """Pull the one video out of the package's data archive (dpkg-deb --fsys-tarfile)."""
    with subprocess.Popen(
        ["dpkg-deb", "--fsys-tarfile", str(deb)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    ) as proc:
        assert proc.stdout is not None
        found = None
        with tarfile.open(fileobj=proc.stdout, mode="r|") as archive:
            for member in archive:
                if member.name.lstrip("./") == MEMBER and member.isfile():
                    source = archive.extractfile(member)
                    if source is None:
                        break
                    found = work / FILE_NAME
                    with found.open("wb") as sink:
                        shutil.copyfileobj(source, sink)
                    break
        proc.stdout.close()
        proc.wait()
    if found is None:
        raise DataError(f"{deb.name}: {MEMBER} not in the package")
    return found


def _run(command: list[str], cwd: Path) -> None:
    try:
        done = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=600, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise DataError(f"{' '.join(command)} failed: {exc}") from exc
    if done.returncode != 0:
        raise DataError(f"{' '.join(command)} failed ({done.returncode}): {done.stderr.strip()[-400:]}")
