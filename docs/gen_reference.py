"""MkDocs hook: the generated pages (the command reference from the argparse parsers, the
data dictionary from experiments/data_dictionary.py, the history from CHANGES.md) are
added to the site at build time, never written into docs/, so they cannot drift."""

from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[1]


def on_files(files, config):
    from shiphandling.cli.reference import cli_reference_markdown
    from shiphandling.experiments.data_dictionary import dictionary_markdown

    pages = {"reference/cli.md": cli_reference_markdown(),
             "reference/data-dictionary.md": dictionary_markdown(),
             "changes.md": (ROOT / "CHANGES.md").read_text(encoding="utf-8")}
    for uri, text in pages.items():
        files.append(File.generated(config, uri, content=text))
    return files
