"""MkDocs hook: one API reference page per yarnmd module, rendered by mkdocstrings.

The modules and their order come from ``extra.api_modules`` in mkdocs.yml (module name:
one line saying what it is). A module of ``yarnmd/`` missing from that list still gets a page,
after the listed ones, so a new module never breaks the build; a listed module that does not
exist is an error, which ``mkdocs build --strict`` turns into a failed build.
"""

from __future__ import annotations

import logging
from pathlib import Path

from mkdocs.structure.files import File

log = logging.getLogger("mkdocs.hooks.api_pages")
NAV_TITLE = "API reference"
PAGE_DIR = "reference"


def modules(config) -> dict[str, str]:
    """The yarnmd modules to document, in order: name -> one-line description."""
    package = Path(config.config_file_path).parent / "yarnmd"
    present = sorted(p.stem for p in package.glob("*.py") if not p.stem.startswith("_"))
    listed = dict(config.extra.get("api_modules") or {})
    for name in listed:
        if name not in present:
            log.warning("extra.api_modules lists %r, but there is no yarnmd/%s.py", name, name)
    unlisted = [name for name in present if name not in listed]
    if unlisted:
        log.info("API reference: modules not in extra.api_modules, added at the end: %s", ", ".join(unlisted))
    out = {name: text for name, text in listed.items() if name in present}
    out.update({name: "" for name in unlisted})
    return out


def page_text(name: str, description: str) -> str:
    """The Markdown of one module's page: a heading, its one line, and the mkdocstrings block."""
    lead = f"{description[0].upper()}{description[1:]}.\n\n" if description else ""
    return (f"# yarnmd.{name}\n\n{lead}::: yarnmd.{name}\n    options:\n      show_root_heading: false\n")


_modules: dict[str, str] = {}


def on_config(config):
    _modules.clear()
    _modules.update(modules(config))
    mods = _modules
    pages = [{"Overview": f"{PAGE_DIR}/index.md"}] + [{name: f"{PAGE_DIR}/{name}.md"} for name in mods]
    for item in config.nav:
        if isinstance(item, dict) and NAV_TITLE in item:
            item[NAV_TITLE] = pages
            break
    else:
        log.warning("mkdocs.yml nav has no %r entry to fill", NAV_TITLE)
    return config


def on_files(files, config):
    mods = _modules
    rows = "\n".join(f"| [`yarnmd.{name}`]({name}.md) | {text} |" for name, text in mods.items())
    index = ("# API reference\n\nFrom the docstrings, one page per module "
             "(`mkdocs.yml`, `extra.api_modules`, lists them).\n\n"
             "The top-level names (`yarnmd.build`, `yarnmd.run`, `yarnmd.load_config`, `yarnmd.Config`, "
             "`yarnmd.Analysis`, `yarnmd.Experiments`) are imported from these modules.\n\n"
             f"| module | what |\n|---|---|\n{rows}\n")
    files.append(File.generated(config, f"{PAGE_DIR}/index.md", content=index))
    for name, text in mods.items():
        files.append(File.generated(config, f"{PAGE_DIR}/{name}.md", content=page_text(name, text)))
    return files
