"""Config trees by dotted path: their settable leaves with docs (``fielddocs``), checked overrides (``apply``) and
the command-line flags generated from them (``flags``: ``--env.<path>``, ``--train.<path>``, ``--help-config``)."""

from omninet_rl.overrides.apply import apply_overrides
from omninet_rl.overrides.fielddocs import leaf_fields

__all__ = ["apply_overrides", "leaf_fields"]
