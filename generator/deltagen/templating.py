"""Jinja2 environment of the emitters: one template file per output kind."""

from __future__ import annotations

from pathlib import Path

import jinja2

TEMPLATE_DIR = Path(__file__).resolve().parents[2] / "templates"

_ENV = jinja2.Environment(
    loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)),
    undefined=jinja2.StrictUndefined,
    trim_blocks=True,
    lstrip_blocks=True,
    keep_trailing_newline=True,
    autoescape=False,
)


def render(template: str, context: dict[str, object]) -> str:
    """Render ``templates/<template>``; the template's name is passed in as ``template_name``."""
    return _ENV.get_template(template).render(template_name=template, **context)
