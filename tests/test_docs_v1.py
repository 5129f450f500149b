"""docs/cranelift_v1.md holds the spec's generated tables, unchanged."""

from pathlib import Path

from crane_env.envs.spec import markdown_tables


def test_cranelift_v1_doc_tables_match_the_spec():
    text = (Path(__file__).resolve().parent.parent / "docs" / "cranelift_v1.md").read_text()
    body = text.split("<!-- spec -->\n", 1)[1].split("\n<!-- /spec -->", 1)[0]
    assert body.strip() == markdown_tables().strip(), (
        "docs/cranelift_v1.md is out of date: regenerate its tables with "
        "`python -m crane_env.envs.spec`")
