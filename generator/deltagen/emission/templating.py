"""Jinja2 environment of the emitters: one template file per output kind."""

from __future__ import annotations

import jinja2

from ..locations import templates_dir

#: ``templates/`` of the repository, or its copy inside an installed wheel.
TEMPLATE_DIR = templates_dir()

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
