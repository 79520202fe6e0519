"""CLI command groups; each module exposes ``register(app)``."""

from __future__ import annotations

import typer


def register_all(app: typer.Typer) -> None:
    # Each command module registers its own commands; order = order in --help.
    from . import campaign as _campaign
    from . import export as _export
    from . import init as _init
    from . import models as _models
    from . import project as _project
    from . import reproduce as _reproduce
    from . import tune as _tune

    _reproduce.register(app)
    _project.register(app)
    _init.register(app)
    _tune.register(app)
    _campaign.register(app)
    _export.register(app)
    _models.register(app)
