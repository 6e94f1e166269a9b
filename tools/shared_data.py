"""Where the shared real tracks live: ``../shared/datasets`` beside the repository root.

CI clones the repository next to ``shared/``. A git worktree (``git worktree add``) sits
elsewhere, so when the folder is not beside this checkout, the one beside the main
checkout (found through the worktree's ``.git`` file) is used. The files are never copied.
"""

from __future__ import annotations

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]


def _main_checkout(root: Path) -> Path | None:
    """The main checkout of a linked worktree (its ``.git`` is a file naming the gitdir)."""
    marker = root / ".git"
    if not marker.is_file():
        return None
    text = marker.read_text(encoding="utf-8").strip()
    if not text.startswith("gitdir:"):
        return None
    gitdir = (root / text.removeprefix("gitdir:").strip()).resolve()
    common = gitdir / "commondir"
    if common.is_file():
        gitdir = (gitdir / common.read_text(encoding="utf-8").strip()).resolve()
    return gitdir.parent


def shared_datasets(root: Path = REPO_ROOT) -> Path:
    """The shared datasets folder for this checkout (``root/../shared/datasets`` first)."""
    beside = root / ".." / "shared" / "datasets"
    if beside.is_dir():
        return beside
    main = _main_checkout(root)
    if main is not None and (main / ".." / "shared" / "datasets").is_dir():
        return main / ".." / "shared" / "datasets"
    return beside


DATASETS = shared_datasets()
