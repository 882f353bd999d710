"""The case-file reference, docs/case-reference.md, generated from the schema."""

from __future__ import annotations

from .schema import SCHEMA
from .toml import dumps_toml


def reference_markdown() -> str:
    """The case-file reference, generated from SCHEMA (docs/case-reference.md is checked against it)."""
    lines = ["# Case-file reference", "",
             "Generated from `mpisph/config/schema.py` by `python -m mpisph --case-reference`; a test checks that "
             "this file matches.", ""]
    for section, keys in SCHEMA.items():
        lines += [f"## [{section}]", "", "| key | type | unit | default | valid | meaning |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for name, key in keys.items():
            if key.choices:
                valid = " / ".join(key.choices)
            elif key.low is not None or key.high is not None:
                lo = "" if key.low is None else (f"> {key.low:g}" if key.low_open else f">= {key.low:g}")
                hi = "" if key.high is None else f"<= {key.high:g}"
                valid = ", ".join(x for x in (lo, hi) if x)
            else:
                valid = ""
            tname = f"list of {key.item.__name__}" if key.type is list else key.type.__name__
            default = dumps_toml({"x": {"v": key.default}}).splitlines()[1][4:]
            lines.append(f"| {name} | {tname} | {key.unit} | {default} | {valid} | {key.doc} |")
        lines.append("")
    return "\n".join(lines)
