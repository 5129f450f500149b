"""The docs as a reference: every relative link resolves, and every figure that README.md quotes
is the one its source table holds.

The README quotes the reproduction's headline and Table 3 figures
(docs/reproduction/reproduction.md), the agents' held-out table and its larger samples
(docs/agents.md), the speed figures (BENCHMARKS.md), the full model's step limits
(docs/model.md) and the failure thresholds (docs/reliability.md). The test reads those tables;
it holds no copy of a number, only which README row or sentence quotes which source cell.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted([ROOT / "README.md", ROOT / "BENCHMARKS.md", ROOT / "CHANGELOG.md",
               *(ROOT / "docs").rglob("*.md")])

# ------------------------------------------------------------------ markdown helpers

_FENCE = re.compile(r"^```.*?^```", re.S | re.M)
_CODE = re.compile(r"`[^`\n]*`")
_LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_NUMBER = re.compile(r"([-+−]?)(\d+(?:\.\d+)?(?:e[-+]?\d+)?)")


def _prose(text: str) -> str:
    """The text without fenced code blocks and inline code (links there are not links)."""
    return _CODE.sub("", _FENCE.sub("", text))


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]|\[([^\]]*)\]\([^)]*\)", lambda m: m.group(1) or "", heading)
    return re.sub(r"[^\w\- ]", "", text.strip().lower()).replace(" ", "-")


def anchors(text: str) -> set[str]:
    """The anchors of a markdown file's headings (a repeated heading gets -1, -2, ...)."""
    seen: dict[str, int] = {}
    out = set()
    for line in _FENCE.sub("", text).splitlines():
        m = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            base = slug(m.group(1))
            n = seen.get(base, 0)
            seen[base] = n + 1
            out.add(base if n == 0 else f"{base}-{n}")
    return out


def broken_links(path: Path) -> list[str]:
    """Relative links (and their #anchors) of a markdown file that do not resolve."""
    text = path.read_text(encoding="utf-8")
    bad = []
    for target in _LINK.findall(_prose(text)):
        if re.match(r"[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto: ...
            continue
        file_part, _, anchor = target.partition("#")
        dest = (path.parent / file_part).resolve() if file_part else path
        if not dest.exists():
            bad.append(f"{target} (no such file)")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(
                dest.read_text(encoding="utf-8")):
            bad.append(f"{target} (no such heading)")
    return bad


def tables(text: str) -> list[list[list[str]]]:
    """Markdown tables of ``text``: header row first, the separator row dropped."""
    out, rows = [], []
    for line in [*_FENCE.sub("", text).splitlines(), ""]:
        if line.lstrip().startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not all(re.fullmatch(r":?-+:?", c) for c in cells):
                rows.append(cells)
        elif rows:
            out.append(rows)
            rows = []
    return out


def _plain(cell: str) -> str:
    """A cell without emphasis, code marks and non-breaking spaces; '+-' written as '±'."""
    return re.sub(r"[*`]|&nbsp;", "", cell).replace("+-", "±").strip()


class Table:
    """A markdown table addressed by row label (first cell) and column header."""

    def __init__(self, rows: list[list[str]], where: str):
        self.header = [_plain(c) for c in rows[0]]
        self.body = rows[1:]
        self.rows = {_plain(r[0]): r for r in self.body}
        self.where = where

    def cell(self, row: str, col: str) -> str:
        assert row in self.rows, f"{self.where}: no row {row!r}"
        assert col in self.header, f"{self.where}: no column {col!r}"
        return self.rows[row][self.header.index(col)]


def table(path: Path, first_col: str, has_col: str) -> Table:
    """The one table of ``path`` whose header starts with ``first_col`` and has ``has_col``."""
    found = [t for t in tables(path.read_text(encoding="utf-8"))
             if _plain(t[0][0]) == first_col and has_col in [_plain(c) for c in t[0]]]
    assert len(found) == 1, f"{path.name}: {len(found)} tables ({first_col!r}, {has_col!r})"
    return Table(found[0], f"{path.name} table ({first_col!r}, {has_col!r})")


def numbers(cell: str) -> list[str]:
    """The signed numbers of a cell as written (sign, digits), e.g. '−1.8 %' -> ['-1.8']."""
    return [("-" if s in ("-", "−") else "") + d for s, d in _NUMBER.findall(_plain(cell))]


def agrees(quoted: str, source: str) -> bool:
    """``quoted`` is ``source`` rounded to the digits ``quoted`` shows (half a unit of its last
    digit either way), and of the same sign."""
    q, s = float(quoted), float(source)
    mantissa = quoted.lstrip("-").split("e")[0]
    digits = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exp = int(quoted.split("e")[1]) if "e" in quoted else 0
    return (q < 0) == (s < 0) and abs(q - s) <= 0.5 * 10.0 ** (exp - digits) * (1 + 1e-9)


def assert_quotes(quoted_cell: str, source_cells: list[str], what: str) -> None:
    """The numbers of a README cell equal, in order, the first number of each source cell."""
    quoted = numbers(quoted_cell)
    source = [numbers(c)[0] for c in source_cells]
    assert len(quoted) == len(source) and all(map(agrees, quoted, source)), (
        f"{what}: README says {quoted_cell!r}, the source says {source_cells!r}")


# ------------------------------------------------------------------ the README's quotes

README = ROOT / "README.md"
REPRODUCTION = ROOT / "docs" / "reproduction" / "reproduction.md"
AGENTS = ROOT / "docs" / "agents.md"
#: the friction study docs/agents.md summarises and links (the measurements behind its agents)
STUDY = ROOT / "docs" / "agents_v1" / "friction" / "study.md"


def agents_docs_text() -> str:
    """docs/agents.md and the friction study, whitespace collapsed: where the agents' figures
    are quoted."""
    return " ".join((AGENTS.read_text() + "\n" + STUDY.read_text()).split())
BENCHMARKS = ROOT / "BENCHMARKS.md"

#: README headline row -> the reproduction's headline row
HEADLINE_ROWS = {
    "lifting power at 32 t": "lifting power at 32 t (Fig. 13)",
    "the top of the container clears the rim": "top of the container clears the rim, 32 t",
    "Y velocity in the hold, 28 t": "Y velocity in the hold, 28 t (Fig. 9)",
    "X displacement in the hold, 28 t": "X displacement in the hold, 28 t (Fig. 11)",
}
#: README headline row -> (Table 3 mass, gap) row of the reproduction
TABLE3_ROWS = {"Table 3 friction power, 28 t, 10 mm": ("28", "10")}
#: README policy row -> row of the agents' held-out table
POLICY_ROWS = {
    "full speed (operator's lever)": "full_speed",
    "linear ramp (VFD default)": "linear_ramp",
    "tuned (CMA-ES, two-phase + S-curve)": "tuned",
    "PPO agent, residual on tuned, 8 M steps": "ppo_agent",
    "SAC agent, residual on tuned, 0.8 M steps": "sac_agent",
}
#: README policy column -> column of the agents' held-out table
POLICY_COLS = {
    "lift time (s)": "lift time (s)",
    "friction + contact energy (kJ)": "friction + contact (kJ)",
    "peak motor power (kW)": "peak motor power (kW)",
}


def readme_table(first_col: str, has_col: str) -> Table:
    return table(README, first_col, has_col)


def test_readme_headline_figures_are_the_reproductions():
    quoted = readme_table("the paper's headline figure", "this model")
    headline = table(REPRODUCTION, "quantity", "agreement")
    t3 = Table(next(t for t in tables(REPRODUCTION.read_text(encoding="utf-8"))
                    if _plain(t[0][0]) == "mass (t)"), "reproduction.md Table 3")
    t3_rows = {(r[0], r[1]): r for r in t3.body}
    assert set(quoted.rows) == set(HEADLINE_ROWS) | set(TABLE3_ROWS), "a README row lacks a source"
    for row, src in HEADLINE_ROWS.items():
        assert_quotes(quoted.cell(row, "paper"), [headline.cell(src, "paper")], row)
        assert_quotes(quoted.cell(row, "this model"), [headline.cell(src, "model")], row)
    for row, key in TABLE3_ROWS.items():
        src = t3_rows[key]
        col = t3.header.index
        assert_quotes(quoted.cell(row, "paper"), [src[col("paper (kW)")]], row)
        assert_quotes(quoted.cell(row, "this model"),
                      [src[col("model, independent ropes (kW)")],
                       src[col("model, equalised ropes (kW)")]], row)


def test_readme_policy_table_is_the_agents_heldout_table():
    quoted = readme_table("policy", "friction + contact energy (kJ)")
    heldout = table(AGENTS, "policy", "friction + contact (kJ)")
    assert set(quoted.rows) == set(POLICY_ROWS), "a README row lacks a source"
    for row, src in POLICY_ROWS.items():
        for col, src_col in POLICY_COLS.items():
            assert_quotes(quoted.cell(row, col), [heldout.cell(src, src_col)], f"{row}, {col}")


#: README sentences -> for each quoted figure in them, (source table, row, column, index of
#: the number in the cell, unit of the README's figure in the source's unit). A figure is
#: "<number>" or "<number> % <word>", where "below" and "shorter" are negative.
PROSE = {
    r"PPO agent is (\S+ % \w+) the tuned profile on these 64 lifts, at a (\S+ % \w+) lift": [
        ("held-out", "ppo_agent", "friction + contact (kJ)", 1, 1.0),
        ("held-out", "ppo_agent", "lift time (s)", 1, 1.0)],
    r"on 256 held-out lifts it is (\S+ % \w+) \(SAC (\S+ % \w+)\)": [
        ("larger", "held-out, 256", "PPO agent", 2, 1.0),
        ("larger", "held-out, 256", "SAC agent", 1, 1.0)],
    r"overdamped sheave modes \((\S+) 1/s\) would cap classical RK4 at (\S+) s;.*?"
    r"which is stable up to (\S+) ms": [
        ("numerics", "bearing, inertial (paper profile)", "stiffest eigenvalue (1/s)", 0, 1.0),
        ("numerics", "bearing, inertial (paper profile)", "limit of classical RK4", 0, 1.0),
        ("numerics", "bearing, inertial (paper profile)", "limit of the kernel's step", 0,
         1e-3)],
}


def test_readme_prose_figures_are_their_tables():
    """Figures in the README's sentences: the agents' margins and the full model's step."""
    text = " ".join(README.read_text(encoding="utf-8").split())
    sources = {"held-out": table(AGENTS, "policy", "friction + contact (kJ)"),
               "larger": table(AGENTS, "set", "paired PPO − tuned (kJ)"),
               "numerics": table(ROOT / "docs" / "model.md", "fidelity (drum support, sheaves)",
                                 "limit of the kernel's step")}
    for pattern, cells in PROSE.items():
        m = re.search(pattern, text)
        assert m, f"README: no sentence matching {pattern!r}"
        for said, (name, row, col, k, unit) in zip(m.groups(), cells, strict=True):
            value, *rest = said.split()
            negative = rest[-1:] in (["below"], ["shorter"])
            signed = ("-" if negative else "") + numbers(value)[0]
            source = float(numbers(sources[name].cell(row, col))[k]) / unit
            assert agrees(signed, repr(source)), f"README says {said!r}; {row}, {col}: {source}"


def test_readme_failure_thresholds_are_the_reliability_tables():
    """The README's failure table gives the thresholds of docs/reliability.md's, in order."""
    quoted = readme_table("reason", "when")
    source = table(ROOT / "docs" / "reliability.md", 'info["failure"]', "cause")
    assert quoted.rows
    for row in quoted.rows:
        said, full = numbers(quoted.cell(row, "when")), numbers(source.cell(row, "cause"))
        rest = iter(full)  # each quoted number must appear, in order, in the source's cell
        assert all(any(agrees(q, f) for f in rest) for q in said), (
            f"failure {row}: README {said}, docs/reliability.md {full}")


def test_readme_speed_figures_are_the_benchmarks():
    """Each row of the README's speed table is a row of a BENCHMARKS.md table, same label."""
    quoted = readme_table("figure", "fast")
    bench = [Table(t, "BENCHMARKS.md") for t in tables(BENCHMARKS.read_text(encoding="utf-8"))
             if _plain(t[0][0]) == "figure"]
    assert quoted.rows
    for row in quoted.rows:
        sources = [t for t in bench if row in t.rows]
        assert len(sources) == 1, f"README speed row {row!r}: {len(sources)} BENCHMARKS rows"
        for col in quoted.header[1:]:
            cell = quoted.cell(row, col)
            if numbers(cell):
                assert_quotes(cell, [sources[0].cell(row, col)], f"{row}, {col}")


# ------------------------------------------------------------------ links


@pytest.mark.parametrize("path", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(path):
    assert broken_links(path) == []


def test_the_docs_checked_include_the_reference_docs():
    names = {str(p.relative_to(ROOT)) for p in DOCS}
    assert {"README.md", "BENCHMARKS.md", "CHANGELOG.md", "docs/design.md",
            "docs/model.md", "docs/agents.md"} <= names


_CITATION = re.compile(r"design\.md(?:\]\([^)]*\))?,?\s*\(?[\"']([^\"'\n]+)[\"']")


def test_every_design_citation_names_a_section_of_docs_design():
    """Code and docs cite the design note as docs/design.md with a section name that exists."""
    design = ROOT / "docs" / "design.md"
    sections = {h for h in re.findall(r"^#{1,6}\s+(.*?)\s*$", design.read_text(encoding="utf-8"),
                                      re.M)}
    files = [p for top in ("crane_env", "tests", "configs", "benchmarks", "scripts", "baselines",
                           "agents", "docs")
             for p in (ROOT / top).rglob("*") if p.suffix in (".py", ".md", ".yaml")]
    cited, bad = 0, []
    for path in [*files, ROOT / "README.md", ROOT / "BENCHMARKS.md"]:
        if path == design or path == Path(__file__):
            continue
        text = path.read_text(encoding="utf-8")
        if re.search(r"shared/design|design\.md section", text):
            bad.append(f"{path.relative_to(ROOT)}: cites the old design note")
        for name in _CITATION.findall(text):
            cited += 1
            if name not in sections:
                bad.append(f"{path.relative_to(ROOT)}: no section {name!r} in docs/design.md")
    assert cited and bad == []


def test_link_check_catches_a_broken_file_and_a_broken_anchor(tmp_path):
    (tmp_path / "a.md").write_text("# Title\n\n## Some section\n", encoding="utf-8")
    doc = tmp_path / "doc.md"
    doc.write_text("[ok](a.md) [ok](a.md#some-section) [ok](#here) [web](https://x.org/y)\n"
                   "`[code](missing.md)`\n\n## Here\n\n"
                   "[gone](missing.md) [bad anchor](a.md#no-such-section)\n", encoding="utf-8")
    assert broken_links(doc) == ["missing.md (no such file)",
                                 "a.md#no-such-section (no such heading)"]


def test_quote_check_rounds_to_the_quoted_digits():
    assert agrees("1.81", "1.808") and agrees("215", "214.5") and agrees("3e-8", "2.9e-8")
    assert not agrees("1.80", "1.808") and not agrees("0.5", "-0.5")
    assert numbers("**3.315 (−1.8 %)**") == ["3.315", "-1.8"]
    assert numbers("within +-0.08 m/s") == numbers("within ±0.08 m/s") == ["0.08"]
