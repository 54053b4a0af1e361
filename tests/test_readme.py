"""The README is a front page: at most 200 lines, the app and the tests are its first two
set-up commands, and the long material lives in docs/ (which it links)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_readme_is_a_front_page():
    n = len(README.splitlines())
    assert n <= 200, f"README.md has {n} lines; move long sections into docs/"


def test_first_two_commands_are_the_app_and_the_tests():
    blocks = re.findall(r"```bash\n(.*?)```", README, flags=re.S)
    assert "streamlit run streamlit_app.py" in blocks[0]
    assert "pytest" in blocks[1]


def test_readme_links_what_it_names():
    for path in re.findall(r"\]\(([^)#:]+)\)", README):  # relative links and the picture
        assert (ROOT / path).exists(), f"README links {path}, which is not in the repo"
    for page in re.findall(r"`(docs/[\w./-]+\.md)`", README):
        assert (ROOT / page).is_file(), f"README names {page}, which is not in the repo"
