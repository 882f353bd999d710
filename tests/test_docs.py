"""The documentation that is generated must match what generates it."""

from pathlib import Path

from mpisph.config import reference_markdown

ROOT = Path(__file__).resolve().parent.parent


def test_case_reference_matches_the_schema():
    assert (ROOT / "docs" / "case-reference.md").read_text().strip() == reference_markdown().strip(), \
        "regenerate with: python -m mpisph --case-reference > docs/case-reference.md"


def test_readme_opens_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    block = text.split("```", 2)[1].strip().splitlines()
    commands = [line for line in block if line.strip() and not line.startswith(("bash", "sh", "#"))]
    assert commands == ["python3 tools/dev.py run", "python3 tools/dev.py test"]
    assert "python3 tools/dev.py test" in (ROOT / ".ci" / "run").read_text()


def test_every_case_file_in_run_loads():
    from mpisph.config import load_case

    for path in sorted((ROOT / "run").glob("*.toml")):
        load_case(path)
